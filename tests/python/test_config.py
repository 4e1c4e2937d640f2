"""Tests of the run configuration (spinodal.config.model)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from spinodal.config.model import (
    ConfigError,
    RunConfig,
    check_against_initial_conditions,
    config_reference_markdown,
    load_config,
)

DOCS = Path(__file__).resolve().parents[2] / "docs" / "config.md"


def _nested(dotted: str, value: object) -> dict:
    """{'a': {'b': value}} from 'a.b'."""
    *sections, key = dotted.split(".")
    data: dict = {key: value}
    for section in reversed(sections):
        data = {section: data}
    return data


def _problems(data: dict) -> str:
    with pytest.raises(ConfigError) as info:
        load_config(data)
    return str(info.value)


def test_defaults_are_the_papers_values() -> None:
    c = load_config({})
    assert (c.eos.a, c.eos.b, c.eos.k_b) == (2.0, 0.5, 1.0)
    assert c.sph.n_ngb == 250
    assert c.sph.alpha_visc == 1.0
    assert c.conduction.kappa0 == 0.05
    assert (c.thermostat.kind, c.thermostat.T0, c.thermostat.tau) == (
        "timescale",
        0.8,
        1.0,
    )
    assert c.quench is None
    assert (c.time.dt_max, c.time.t_max, c.time.courant) == (5e-4, 50.0, 0.3)
    assert c.physics.momentum and c.physics.viscosity and c.physics.conduction
    assert (c.output.interval, c.output.snapshots, c.output.histogram_bins) == (
        0.05,
        [],
        50,
    )
    assert c.checkpoint.interval_wall_s == 600.0
    assert c.threads == 0
    assert load_config({}) == RunConfig()


BAD_VALUES = [
    ("eos.a", -0.1),
    ("eos.b", -1.0),
    ("eos.k_b", 0.0),
    ("eos.k_b", -1.0),
    ("sph.n_ngb", 0),
    ("sph.n_ngb", -5),
    ("sph.alpha_visc", -1.0),
    ("conduction.kappa0", -0.01),
    ("thermostat.T0", 0.0),
    ("thermostat.T0", -0.5),
    ("quench.T0", 0.0),
    ("quench.T0", -1.0),
    ("time.dt_max", 0.0),
    ("time.dt_max", -1e-3),
    ("time.t_max", -1.0),
    ("time.courant", 0.0),
    ("time.courant", 1.5),
    ("output.interval", 0.0),
    ("output.histogram_bins", 0),
    ("checkpoint.interval_wall_s", 0.0),
    ("threads", -1),
]


@pytest.mark.parametrize(("key", "value"), BAD_VALUES)
def test_out_of_range_values_are_refused_naming_key_range_and_value(key: str, value: float) -> None:
    message = _problems(_nested(key, value))
    line = next(x.strip() for x in message.splitlines() if key in x)
    assert line.startswith(f"{key}: must be ")
    assert repr(value) in line
    assert any(op in line for op in ("> ", ">= ", "in ("))


@pytest.mark.parametrize("value", [float("nan"), float("inf")])
@pytest.mark.parametrize("key", ["eos.a", "time.dt_max", "output.interval"])
def test_non_finite_numbers_are_refused(key: str, value: float) -> None:
    assert f"{key}: must be a finite number" in _problems(_nested(key, value))


def test_courant_message_shows_the_whole_interval() -> None:
    assert "time.courant: must be in (0, 1] (got 1.5)" in _problems({"time": {"courant": 1.5}})


@pytest.mark.parametrize("tau", [0.0, -1.0, float("nan")])
def test_tau_must_be_positive_for_the_timescale_thermostat(tau: float) -> None:
    message = _problems({"thermostat": {"kind": "timescale", "tau": tau}})
    assert "thermostat.tau: must be" in message
    assert repr(tau) in message


def test_tau_message_matches_the_documented_form() -> None:
    message = _problems({"thermostat": {"tau": -1.0}})
    assert "thermostat.tau: must be > 0 for kind 'timescale' (got -1.0)" in message


@pytest.mark.parametrize("kind", ["scaling", "none"])
def test_tau_is_ignored_for_other_kinds(kind: str) -> None:
    c = load_config({"thermostat": {"kind": kind, "tau": -1.0}})
    assert c.thermostat.kind == kind


def test_infinite_tau_is_allowed() -> None:
    c = load_config({"thermostat": {"tau": math.inf}})
    assert c.thermostat.tau == math.inf
    assert load_config(yaml.safe_load(c.to_yaml())) == c


def test_thermostat_kind_is_checked() -> None:
    message = _problems({"thermostat": {"kind": "berendsen"}})
    assert "thermostat.kind: must be one of 'timescale', 'scaling', 'none'" in message
    assert "'berendsen'" in message


@pytest.mark.parametrize("snapshots", [[-0.1], [60.0], [1.0, 51.0]])
def test_snapshot_times_must_lie_within_the_run(snapshots: list[float]) -> None:
    message = _problems({"output": {"snapshots": snapshots}})
    assert "output.snapshots: every time must be within [0, time.t_max = 50]" in message


def test_snapshot_times_checked_against_the_given_t_max() -> None:
    assert "time.t_max = 1" in _problems({"time": {"t_max": 1.0}, "output": {"snapshots": [2.0]}})
    c = load_config({"time": {"t_max": 1.0}, "output": {"snapshots": [1.0, 0.0, 0.5]}})
    assert c.output.snapshots == [0.0, 0.5, 1.0]


def test_quench_section() -> None:
    assert load_config({"quench": None}).quench is None
    assert load_config({"quench": {"T0": 0.6}}).quench.T0 == 0.6
    assert "quench.T0: required key is missing" in _problems({"quench": {}})


@pytest.mark.parametrize(
    ("data", "key"),
    [
        ({"eos": {"c": 1.0}}, "eos.c"),
        ({"sph": {"nngb": 250}}, "sph.nngb"),
        ({"conduction": {"kappa": 0.1}}, "conduction.kappa"),
        ({"thermostat": {"t0": 0.8}}, "thermostat.t0"),
        ({"quench": {"T0": 0.8, "tau": 1.0}}, "quench.tau"),
        ({"time": {"dt": 1e-3}}, "time.dt"),
        ({"physics": {"gravity": True}}, "physics.gravity"),
        ({"output": {"every": 1.0}}, "output.every"),
        ({"checkpoint": {"interval": 1.0}}, "checkpoint.interval"),
        ({"threadz": 4}, "threadz"),
    ],
)
def test_unknown_keys_are_refused_at_every_level(data: dict, key: str) -> None:
    assert f"{key}: unknown key" in _problems(data)


@pytest.mark.parametrize(
    ("key", "value", "expected"),
    [
        ("eos.a", "2.0", "must be a number"),
        ("eos.b", [0.5], "must be a number"),
        ("eos.k_b", True, "must be a number"),
        ("sph.n_ngb", 250.0, "must be an integer"),
        ("sph.n_ngb", "250", "must be an integer"),
        ("thermostat.T0", None, "must be a number"),
        ("thermostat.kind", 1, "must be one of"),
        ("time.t_max", "50", "must be a number"),
        ("physics.momentum", "yes", "must be true or false"),
        ("physics.conduction", 1, "must be true or false"),
        ("output.snapshots", 1.0, "must be a list"),
        ("output.snapshots", ["1.0"], "must be a number"),
        ("output.histogram_bins", 50.5, "must be an integer"),
        ("threads", "4", "must be an integer"),
        ("eos", 3, "must be a mapping"),
    ],
)
def test_wrong_types_are_refused(key: str, value: object, expected: str) -> None:
    message = _problems(_nested(key, value))
    assert key in message
    assert expected in message


def test_ints_are_accepted_for_floats() -> None:
    c = load_config({"eos": {"a": 2, "b": 0}, "time": {"t_max": 10}})
    assert c.eos.a == 2.0 and isinstance(c.eos.a, float)
    assert c.time.t_max == 10.0


def test_every_problem_is_listed_one_per_line() -> None:
    bad = {
        "eos": {"a": -1.0, "zz": 0},
        "time": {"courant": 2.0},
        "output": {"snapshots": [99.0], "histogram_bins": 0},
        "threads": -2,
    }
    with pytest.raises(ConfigError) as info:
        load_config(bad)
    problems = info.value.problems
    keys = [p.split(":")[0] for p in problems]
    assert keys == [
        "eos.a",
        "eos.zz",
        "time.courant",
        "output.histogram_bins",
        "threads",
        "output.snapshots",
    ]
    assert str(info.value).splitlines()[1:] == [f"  {p}" for p in problems]
    assert isinstance(info.value, ValueError)


def test_round_trip_through_yaml(tmp_path: Path) -> None:
    c = load_config(
        {
            "thermostat": {"kind": "scaling", "T0": 0.6},
            "quench": {"T0": 0.6},
            "time": {"t_max": 2.0, "dt_max": 1e-4},
            "output": {"snapshots": [0.0, 1.0, 2.0]},
            "physics": {"conduction": False},
            "threads": 2,
        }
    )
    text = c.to_yaml()
    assert load_config(yaml.safe_load(text)) == c
    path = tmp_path / "run.yaml"
    path.write_text(text)
    assert load_config(path) == c
    assert load_config(str(path)) == c
    full = yaml.safe_load(load_config({}).to_yaml())
    assert set(full) == set(RunConfig.model_fields)
    assert full["quench"] is None


def test_yaml_file_reading(tmp_path: Path) -> None:
    path = tmp_path / "run.yaml"
    path.write_text("time:\n  dt_max: 5e-4\n  t_max: 1E1\neos:\n")
    c = load_config(path)
    assert c.time.dt_max == 5e-4 and c.time.t_max == 10.0
    assert c.eos == RunConfig().eos
    path.write_text("")
    assert load_config(path) == RunConfig()


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("time: [\n", "not valid YAML"),
        ("time: {}\ntime: {}\n", "duplicate key 'time'"),
        ("- 1\n- 2\n", "top level must be a mapping"),
    ],
)
def test_bad_yaml_files_are_refused(tmp_path: Path, text: str, expected: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=expected) as info:
        load_config(path)
    assert str(path) in str(info.value)


def test_missing_file_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="file not found"):
        load_config(tmp_path / "nope.yaml")


def test_config_is_read_only() -> None:
    c = load_config({})
    with pytest.raises(ValueError):
        c.eos.a = 3.0  # type: ignore[misc]


def test_check_against_initial_conditions() -> None:
    c = load_config({})
    check_against_initial_conditions(c, 0.5)
    with pytest.raises(ConfigError) as info:
        check_against_initial_conditions(c, 2.0)
    assert "eos.b" in str(info.value) and "rho0 = 2" in str(info.value)
    with pytest.raises(ConfigError, match="eos.b"):
        check_against_initial_conditions(load_config({"eos": {"b": 1.0}}), 1.5)
    check_against_initial_conditions(load_config({"eos": {"a": 0, "b": 0}}), 100.0)
    with pytest.raises(ConfigError, match="mean density"):
        check_against_initial_conditions(c, float("nan"))


def test_reference_lists_every_key_with_its_default() -> None:
    text = config_reference_markdown()
    assert "| key | type | default | allowed range | description |" in text
    for section, model in RunConfig.model_fields.items():
        sub = getattr(model.annotation, "model_fields", None)
        if section == "quench":
            assert "| `quench.T0` | float | required | > 0 |" in text
        elif sub is None:
            assert f"| `{section}` |" in text
        else:
            for key in sub:
                assert f"| `{section}.{key}` |" in text
    assert "| `time.dt_max` | float | `0.0005` | > 0 |" in text
    assert "| `time.courant` | float | `0.3` | in (0, 1] |" in text


def test_docs_match_the_generator() -> None:
    assert DOCS.read_text(encoding="utf-8") == config_reference_markdown(), (
        "docs/config.md is stale: run "
        "`PYTHONPATH=python python -m spinodal.config > docs/config.md`"
    )
