# Definitions of the paper check (rules/paper_check.smk): its config file, run paths and
# run configurations.

# The default file lives in the checkout (the workflow may run in another directory).
PC_CONFIG = config.get(
    "paper_check", str(Path(workflow.basedir).parent / "config" / "paper_check.yaml")
)
PAPER_CHECK = yaml.safe_load(Path(PC_CONFIG).read_text(encoding="utf-8"))
PC_DIR = "results/paper_check"
PC_DOCS = f"{PAGES}/paper_check"
PC_FIGURES = ["fig3", "fig6", "fig7"]


def _couplings(scene):
    """(thermostat kind, tau path value) of every coupling of a scene."""
    return [GRID_CONFIGS.coupling_of(c) for c in scene["couplings"]]


def pc_seeds(variant, part):
    """Glass seeds of one variant: `seeds`, or the variant's own in `seeds_by_variant`."""
    block = PAPER_CHECK[part]
    return block.get("seeds_by_variant", {}).get(variant, block["seeds"])


def pc_run(variant, seed, T0, kind, tau, t_max):
    """The run file of one paper-check run. The path holds every setting that tells two
    runs apart, so the check and the model study share the runs they have in common."""
    return (
        f"{PC_DIR}/runs/variant~{variant}/seed~{seed}/T0~{fmt(T0)}/"
        f"thermostat~{kind}/tau~{tau}/t_max~{fmt(t_max)}/run.nc"
    )


def pc_runs(variant, part):
    """Run files of one variant for the scenes and seeds of `check` or `model_study`."""
    return [
        pc_run(variant, seed, scene["T0"], kind, tau, scene["t_max"])
        for seed in pc_seeds(variant, part)
        for scene in PAPER_CHECK[part]["scenes"]
        for kind, tau in _couplings(scene)
    ]


def pc_run_config_yaml(wildcards):
    """The run YAML of one paper-check run: run settings, variant, scene
    (spinodal.run.grid.paper_check_run_config)."""
    cfg = GRID_CONFIGS.paper_check_run_config(
        PAPER_CHECK,
        variant=wildcards.variant,
        T0=wildcards.T0,
        thermostat=wildcards.thermostat,
        tau=wildcards.tau,
        t_max=wildcards.t_max,
    )
    header = f"Paper-check run, variant {wildcards.variant} (config/paper_check.yaml)."
    return GRID_CONFIGS.run_yaml(cfg, header)


PC_GLASS = "results/glass/L~{}/N~{}/ngb~{}/seed~{{seed}}/glass.nc".format(
    fmt(PAPER_CHECK.get("box_length", 1.0)), PAPER_CHECK["n_particles"], PAPER_CHECK["n_ngb"]
)
PC_CHECK = PAPER_CHECK["check"]["variant"]
PC_VARIANTS = list(PAPER_CHECK["variants"])
