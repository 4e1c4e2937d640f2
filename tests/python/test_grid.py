"""The study's grid and the run configurations (spinodal.run.grid): paths, couplings,
layers and overrides, and every generated configuration valid for the run."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from spinodal.config.model import load_config
from spinodal.run import grid

REPO = Path(__file__).resolve().parents[2]


def _study(**changes: object) -> dict:
    study = yaml.safe_load((REPO / "config" / "test.yaml").read_text())
    study.update(changes)
    return study


def test_fmt_writes_numbers_as_paths_do() -> None:
    assert [grid.fmt(v) for v in (0.8, 1e-4, 10.0, math.inf, "0.050")] == [
        "0.8", "0.0001", "10", "inf", "0.05",
    ]  # fmt: skip


def test_couplings_and_scenes() -> None:
    assert grid.couplings([1e-4, 10.0], pt=True, st=True) == [
        ("timescale", "0.0001"), ("timescale", "10"), ("none", "inf"), ("scaling", "0"),
    ]  # fmt: skip
    assert grid.couplings([], pt=False, st=True) == [("scaling", "0")]
    assert grid.coupling_of("PT") == ("none", "inf") and grid.coupling_of(1.0) == ("timescale", "1")
    study = _study(seeds=[1, 2])
    scenes = grid.scenes(study)
    T0s, taus = study["grid"]["T0"], study["grid"]["tau"]
    assert len(scenes) == 2 * len(T0s) * (len(taus) + 2)
    assert {"seed": 2, "T0": grid.fmt(T0s[-1]), "thermostat": "none", "tau": "inf"} in scenes
    assert scenes == sorted(scenes, key=lambda s: s["seed"])  # seed by seed
    # More seeds at one T0: that T0's runs for each of its seeds, the others for `seeds`.
    study = _study(seeds=[1], seeds_by_T0={T0s[0]: [1, 2, 3]})
    scenes = grid.scenes(study)
    assert len(scenes) == (len(T0s) + 2) * (len(taus) + 2)
    assert {s["seed"] for s in scenes if s["T0"] == grid.fmt(T0s[0])} == {1, 2, 3}
    assert {s["seed"] for s in scenes if s["T0"] != grid.fmt(T0s[0])} == {1}
    assert grid.seeds_at(study, str(T0s[0])) == [1, 2, 3] and grid.seeds_at(study, T0s[1]) == [1]


def test_tau_value() -> None:
    assert grid.tau_value("none", "inf") == math.inf
    assert grid.tau_value("scaling", "0") == 0.0
    assert grid.tau_value("timescale", "0.01") == 0.01


def test_deep_merge_is_recursive_and_leaves_its_inputs() -> None:
    base = {"sph": {"n_ngb": 40, "balsara": True}, "time": {"t_max": 1.0}}
    extra = {"sph": {"balsara": False}, "threads": 2}
    merged = grid.deep_merge(base, extra)
    assert merged == {"sph": {"n_ngb": 40, "balsara": False}, "time": {"t_max": 1.0}, "threads": 2}
    assert base["sph"]["balsara"] is True  # a copy, not the input changed
    merged["sph"]["n_ngb"] = 1
    assert base["sph"]["n_ngb"] == 40


def test_study_run_config_builds_the_scene() -> None:
    study = _study()
    T0 = grid.fmt(study["output"]["snapshots"]["T0"][0])
    cfg = grid.study_run_config(
        study, T0=T0, thermostat="timescale", tau="10", seed="1", n_ngb="40", dt_max="0.005"
    )
    assert cfg["thermostat"] == {"kind": "timescale", "T0": float(T0), "tau": 10.0}
    assert cfg["quench"] == {"T0": float(T0)}
    assert cfg["sph"]["n_ngb"] == 40 and cfg["time"]["dt_max"] == 0.005
    assert cfg["time"]["t_max"] == study["resolution"]["t_max"]
    assert cfg["output"]["snapshots"] == [float(t) for t in study["output"]["snapshots"]["times"]]
    assert cfg["sph"]["viscosity_sound_speed"] == study["run"]["sph"]["viscosity_sound_speed"]
    # No snapshots at a T0 not listed for them; no tau for the other couplings.
    other = grid.study_run_config(
        study, T0="5", thermostat="none", tau="inf", seed="1", n_ngb="40", dt_max="0.005"
    )
    assert other["output"]["snapshots"] == [] and "tau" not in other["thermostat"]
    # The initial scatter: the glass's own (no noise section) or the path's sigma_rho.
    assert "noise" not in cfg
    noisy = grid.study_run_config(
        study, T0=T0, thermostat="scaling", tau="0", seed="1", n_ngb="40", dt_max="0.005",
        sigma_rho="0.00035",
    )  # fmt: skip
    assert noisy["noise"] == {"sigma_rho": 3.5e-4}
    assert grid.sigma_path(None) == grid.sigma_path("glass") == "glass"
    assert grid.sigma_path(3.5e-4) == "0.00035"


def test_study_overrides_select_by_point_and_trim_snapshots() -> None:
    study = _study()
    T0 = grid.fmt(study["output"]["snapshots"]["T0"][0])
    study["overrides"] = [
        {"match": {"T0": float(T0), "thermostat": "scaling"}, "run": {"time": {"t_max": 1.9}}},
        {"match": {"seed": 2}, "run": {"threads": 3}},
        {"match": {"T0": [0.6, 0.7], "tau": [1e-3, 1e-2]}, "run": {"time": {"t_max": 2.0}}},
    ]
    hit = grid.study_run_config(
        study, T0=T0, thermostat="scaling", tau="0", seed="1", n_ngb="40", dt_max="0.005"
    )
    times = study["output"]["snapshots"]["times"]
    assert hit["time"]["t_max"] == 1.9
    assert hit["output"]["snapshots"] == [t for t in times if t <= 1.9] != times
    assert "threads" not in hit
    miss = grid.study_run_config(
        study, T0=T0, thermostat="none", tau="inf", seed="2", n_ngb="40", dt_max="0.005"
    )
    assert miss["time"]["t_max"] == study["resolution"]["t_max"] and miss["threads"] == 3
    # A list matches any of its values.
    for T0_listed, tau in (("0.6", "0.01"), ("0.7", "0.001")):
        short = grid.study_run_config(
            study, T0=T0_listed, thermostat="timescale", tau=tau, seed="1", n_ngb="40",
            dt_max="0.005",
        )  # fmt: skip
        assert short["time"]["t_max"] == 2.0
    other = grid.study_run_config(
        study, T0="0.8", thermostat="timescale", tau="0.01", seed="1", n_ngb="40", dt_max="0.005"
    )
    assert other["time"]["t_max"] == study["resolution"]["t_max"]


def test_paper_check_run_config_layers_run_then_variant() -> None:
    check = yaml.safe_load((REPO / "config" / "paper_check.yaml").read_text())
    cfg = grid.paper_check_run_config(
        check, variant="paper", T0="0.8", thermostat="timescale", tau="0.0001", t_max="4"
    )
    assert cfg["sph"]["n_ngb"] == check["n_ngb"]
    assert cfg["time"] == {"t_max": 4.0, **check["run"]["time"]}
    assert cfg["noise"] == check["variants"]["paper"]["noise"]
    assert cfg["thermostat"] == {"kind": "timescale", "T0": 0.8, "tau": 1e-4}
    with pytest.raises(ValueError, match="variant 'nope'"):
        grid.paper_check_run_config(
            check, variant="nope", T0="0.8", thermostat="none", tau="inf", t_max="4"
        )


@pytest.mark.parametrize("name", ["test.yaml", "config.yaml", "quick.yaml", "paper.yaml"])
def test_every_study_run_config_is_a_valid_run_config(name: str) -> None:
    study = yaml.safe_load((REPO / "config" / name).read_text())
    res = study["resolution"]
    for scene in grid.scenes(study):
        cfg = grid.study_run_config(
            study, **{k: scene[k] for k in ("T0", "thermostat", "tau", "seed")},
            n_ngb=res["n_ngb"], dt_max=res["dt_max"],
            sigma_rho=grid.sigma_path(res.get("sigma_rho")),
        )  # fmt: skip
        text = grid.run_yaml(cfg, "a header")
        assert text.startswith("# a header\n")
        run = load_config(yaml.safe_load(text))
        assert run.thermostat.kind == scene["thermostat"]
        assert run.quench is not None and run.quench.T0 == float(scene["T0"])
