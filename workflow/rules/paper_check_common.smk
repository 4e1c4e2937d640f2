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
PC_PARTS = ["check", "model_study", "grid_check"]
# The check at L = 1 as published (docs/paper_check/paper_check.csv): the reference the
# small-box check is set beside. It costs hours to remake (`publish_paper_check`).
PC_PUBLISHED_CHECK = Path(workflow.basedir).parent / "docs" / "paper_check" / "paper_check.csv"


def _couplings(scene):
    """(thermostat kind, tau path value) of every coupling of a scene."""
    return [GRID_CONFIGS.coupling_of(c) for c in scene["couplings"]]


def pc_resolution(part):
    """(box length, N) of one part: its own `box_length` and `n_particles`, else the file's."""
    block = PAPER_CHECK[part]
    box = block.get("box_length", PAPER_CHECK.get("box_length", 1.0))
    return fmt(box), int(block.get("n_particles", PAPER_CHECK["n_particles"]))


def pc_seeds(variant, part, scene=None):
    """Glass seeds of one variant and scene: the scene's own `seeds`, else the variant's in
    `seeds_by_variant`, else the part's `seeds`."""
    block = PAPER_CHECK[part]
    if scene is not None and "seeds" in scene:
        return scene["seeds"]
    return block.get("seeds_by_variant", {}).get(variant, block["seeds"])


def pc_run(variant, seed, T0, kind, tau, t_max, box="1", N=None):
    """The run file of one paper-check run. The path holds every setting that tells two
    runs apart, so the check and the model study share the runs they have in common."""
    N = PAPER_CHECK["n_particles"] if N is None else N
    return (
        f"{PC_DIR}/runs/L~{box}/N~{N}/variant~{variant}/seed~{seed}/T0~{fmt(T0)}/"
        f"thermostat~{kind}/tau~{tau}/t_max~{fmt(t_max)}/run.nc"
    )


def pc_runs(variant, part):
    """Run files of one variant for the scenes and seeds of `check`, `model_study` or
    `grid_check`."""
    box, N = pc_resolution(part)
    return [
        pc_run(variant, seed, scene["T0"], kind, tau, scene["t_max"], box, N)
        for scene in PAPER_CHECK[part]["scenes"]
        for seed in pc_seeds(variant, part, scene)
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


def pc_glass(wildcards):
    """The glass of one paper-check run (the study's glass rule) at its box and N."""
    return "results/glass/L~{}/N~{}/ngb~{}/seed~{}/glass.nc".format(
        wildcards.L, wildcards.N, PAPER_CHECK["n_ngb"], wildcards.seed
    )


PC_CHECK = PAPER_CHECK["check"]["variant"]
# The check over the grid is optional in a paper-check file (a tiny one may leave it out).
PC_GRID_CHECK = PAPER_CHECK.get("grid_check", {}).get("variant")
PC_VARIANTS = list(PAPER_CHECK["variants"])
