# The paper check at the paper's resolution (target `paper_check`) and the controlled
# study of the model choices (target `model_study`), from config/paper_check.yaml; not
# part of `all`. The runs reuse the study's glass rule; each run is one job on
# `threads` cores. Tables and figures go to results/paper_check/ and, by the targets,
# to docs/paper_check/.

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
    return header + yaml.safe_dump(cfg, sort_keys=False)


PC_GLASS = "results/glass/N~{}/ngb~{}/seed~{{seed}}/glass.nc".format(
    PAPER_CHECK["n_particles"], PAPER_CHECK["n_ngb"]
)
PC_CHECK = PAPER_CHECK["check"]["variant"]
PC_VARIANTS = list(PAPER_CHECK["variants"])


rule paper_check_run_config:
    output:
        f"{PC_DIR}/{{part}}/variant~{{variant}}/seed~{{seed}}/T0~{{T0}}/thermostat~{{thermostat}}/tau~{{tau}}/config.yaml",
    wildcard_constraints:
        part="check|model_study",
        seed=r"\d+",
        thermostat="timescale|scaling|none",
    params:
        yaml=pc_run_config_yaml,
    localrule: True
    shell:
        "printf '%s' {params.yaml:q} > {output}"


rule paper_check_run:
    input:
        config=f"{PC_DIR}/{{part}}/variant~{{variant}}/seed~{{seed}}/T0~{{T0}}/thermostat~{{thermostat}}/tau~{{tau}}/config.yaml",
        glass=PC_GLASS,
    output:
        f"{PC_DIR}/{{part}}/variant~{{variant}}/seed~{{seed}}/T0~{{T0}}/thermostat~{{thermostat}}/tau~{{tau}}/run.nc",
    log:
        f"results/logs/paper_check/{{part}}/variant~{{variant}}/seed~{{seed}}/T0~{{T0}}/thermostat~{{thermostat}}/tau~{{tau}}.log",
    wildcard_constraints:
        part="check|model_study",
        seed=r"\d+",
        thermostat="timescale|scaling|none",
    params:
        engine=ENGINE_ID,
    threads: int(PAPER_CHECK["run"].get("threads", 2))
    shell:
        "python -m spinodal.cli run {input.config} --ic {input.glass} --out {output}"
        " --threads {threads} > {log} 2>&1"


rule paper_check_reduce:
    input:
        runs=lambda w: pc_runs(w.variant, w.part),
        code=package_code("study", "io"),
    output:
        f"{PC_DIR}/{{part}}/variant~{{variant}}/study.nc",
    wildcard_constraints:
        part="check|model_study",
    log:
        f"results/logs/paper_check/{{part}}/variant~{{variant}}/reduce.log",
    localrule: True
    shell:
        "python -m spinodal.cli reduce {input.runs} --out {output} > {log} 2>&1"


rule paper_check_table:
    input:
        study=f"{PC_DIR}/{{part}}/variant~{{variant}}/study.nc",
        code=package_code("paper_check", "fits", "study"),
    output:
        md=f"{PC_DIR}/{{part}}/variant~{{variant}}/paper_check.md",
        csv=f"{PC_DIR}/{{part}}/variant~{{variant}}/paper_check.csv",
    wildcard_constraints:
        part="check|model_study",
    log:
        f"results/logs/paper_check/{{part}}/variant~{{variant}}/table.log",
    localrule: True
    shell:
        "python -m spinodal.paper_check --study {input.study} --out {output.md} > {log} 2>&1"


rule paper_check_figure:
    input:
        study=f"{PC_DIR}/check/variant~{PC_CHECK}/study.nc",
        code=package_code("figures", "tables", "fits", "theory", "analysis", "study"),
    output:
        pdf=f"{PC_DIR}/check/figures/{{figure}}.pdf",
        png=f"{PC_DIR}/check/figures/{{figure}}.png",
    wildcard_constraints:
        figure="|".join(PC_FIGURES),
    log:
        f"results/logs/paper_check/figures/{{figure}}.log",
    localrule: True
    shell:
        "python -m spinodal.cli figure {wildcards.figure} --study {input.study}"
        " --T0 0.8 --out {output.pdf} > {log} 2>&1"


rule paper_check:
    input:
        table=f"{PC_DIR}/check/variant~{PC_CHECK}/paper_check.md",
        csv=f"{PC_DIR}/check/variant~{PC_CHECK}/paper_check.csv",
        figures=expand(f"{PC_DIR}/check/figures/{{figure}}.png", figure=PC_FIGURES),
    output:
        table=f"{PC_DOCS}/paper_check.md",
        csv=f"{PC_DOCS}/paper_check.csv",
        figures=expand(f"{PC_DOCS}/{{figure}}.png", figure=PC_FIGURES),
    localrule: True
    run:
        shutil.copyfile(input.table, output.table)
        shutil.copyfile(input.csv, output.csv)
        for src, dst in zip(input.figures, output.figures):
            shutil.copyfile(src, dst)


rule model_study:
    input:
        tables=expand(
            f"{PC_DIR}/model_study/variant~{{variant}}/paper_check.csv", variant=PC_VARIANTS
        ),
        code=package_code("paper_check"),
    output:
        f"{PC_DOCS}/model_study.md",
    params:
        variants=" ".join(
            f"{v}={PC_DIR}/model_study/variant~{v}/paper_check.csv" for v in PC_VARIANTS
        ),
        config=PC_CONFIG,
    localrule: True
    shell:
        "python -m spinodal.paper_check --combine {params.variants}"
        " --variants-config {params.config} --out {output}"
