# Definitions of the paper check (rules/paper_check.smk): its config file, run paths and
# run configurations.

# The default file lives in the checkout (the workflow may run in another directory).
PC_CONFIG = config.get(
    "paper_check", str(Path(workflow.basedir).parent / "config" / "paper_check.yaml")
)
PAPER_CHECK = yaml.safe_load(Path(PC_CONFIG).read_text(encoding="utf-8"))
PC_DIR = "results/paper_check"
PC_DOCS = "docs/paper_check"
PC_FIGURES = ["fig3", "fig6", "fig7"]


def _couplings(scene):
    """(thermostat kind, tau path value) of every coupling of a scene."""
    out = []
    for c in scene["couplings"]:
        if c == "ST":
            out.append(("scaling", "0"))
        elif c == "PT":
            out.append(("none", "inf"))
        else:
            out.append(("timescale", fmt(c)))
    return out


def pc_runs(variant, part):
    """Run files of one variant for the scenes and seeds of `check` or `model_study`."""
    block = PAPER_CHECK[part]
    return [
        f"{PC_DIR}/{part}/variant~{variant}/seed~{seed}/T0~{fmt(scene['T0'])}/"
        f"thermostat~{kind}/tau~{tau}/run.nc"
        for seed in block["seeds"]
        for scene in block["scenes"]
        for kind, tau in _couplings(scene)
    ]


def _scene_t_max(part, T0, kind, tau):
    for scene in PAPER_CHECK[part]["scenes"]:
        if math.isclose(float(scene["T0"]), T0) and (kind, tau) in _couplings(scene):
            return float(scene["t_max"])
    raise WorkflowError(f"paper check: no {part} scene for T0 = {T0}, {kind}, tau = {tau}")


def pc_run_config_yaml(wildcards):
    """The run YAML of one paper-check run: run settings, variant, scene."""
    T0 = float(wildcards.T0)
    thermostat = {"kind": wildcards.thermostat, "T0": T0}
    if wildcards.thermostat == "timescale":
        thermostat["tau"] = float(wildcards.tau)
    cfg = {
        "sph": {"n_ngb": int(PAPER_CHECK["n_ngb"])},
        "conduction": {"kappa0": float(PAPER_CHECK["kappa0"])},
        "thermostat": thermostat,
        "quench": {"T0": T0},
        "time": {"t_max": _scene_t_max(wildcards.part, T0, wildcards.thermostat, wildcards.tau)},
    }
    cfg = deep_merge(cfg, PAPER_CHECK["run"])
    cfg = deep_merge(cfg, PAPER_CHECK["variants"][wildcards.variant])
    header = f"# Paper-check run, variant {wildcards.variant} (config/paper_check.yaml).\n"
    return header + yaml.safe_dump(cfg, sort_keys=True)


PC_GLASS = "results/glass/N~{}/ngb~{}/seed~{{seed}}/glass.nc".format(
    PAPER_CHECK["n_particles"], PAPER_CHECK["n_ngb"]
)
PC_CHECK = PAPER_CHECK["check"]["variant"]
PC_VARIANTS = list(PAPER_CHECK["variants"])
