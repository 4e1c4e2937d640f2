# The paper check at the paper's resolution (target `paper_check`) and the controlled
# study of the model choices (target `model_study`), from config/paper_check.yaml; not
# part of `all`. The runs reuse the study's glass rule; each run is one job on
# `threads` cores. Tables and figures go to results/paper_check/ and, by the targets,
# to the page results/docs/paper_check/ (`publish_paper_check` copies it to docs/).

rule paper_check_run_config:
    output:
        f"{PC_DIR}/runs/L~{{L}}/N~{{N}}/variant~{{variant}}/seed~{{seed}}/T0~{{T0}}/thermostat~{{thermostat}}/tau~{{tau}}/t_max~{{t_max}}/config.yaml",
    wildcard_constraints:
        L=r"[0-9.]+",
        N=r"\d+",
        seed=r"\d+",
        thermostat="timescale|scaling|none",
    log:
        f"results/logs/paper_check/runs/L~{{L}}/N~{{N}}/variant~{{variant}}/seed~{{seed}}/T0~{{T0}}/thermostat~{{thermostat}}/tau~{{tau}}/t_max~{{t_max}}.config.log",
    params:
        yaml=pc_run_config_yaml,
    localrule: True
    conda:
        "../envs/spinodal.yaml"
    shell:
        "printf '%s' {params.yaml:q} > {output} 2> {log}"


rule paper_check_run:
    input:
        config=f"{PC_DIR}/runs/L~{{L}}/N~{{N}}/variant~{{variant}}/seed~{{seed}}/T0~{{T0}}/thermostat~{{thermostat}}/tau~{{tau}}/t_max~{{t_max}}/config.yaml",
        glass=pc_glass,
    output:
        f"{PC_DIR}/runs/L~{{L}}/N~{{N}}/variant~{{variant}}/seed~{{seed}}/T0~{{T0}}/thermostat~{{thermostat}}/tau~{{tau}}/t_max~{{t_max}}/run.nc",
    log:
        f"results/logs/paper_check/runs/L~{{L}}/N~{{N}}/variant~{{variant}}/seed~{{seed}}/T0~{{T0}}/thermostat~{{thermostat}}/tau~{{tau}}/t_max~{{t_max}}.log",
    benchmark:
        f"results/benchmarks/paper_check/runs/L~{{L}}/N~{{N}}/variant~{{variant}}/seed~{{seed}}/T0~{{T0}}/thermostat~{{thermostat}}/tau~{{tau}}/t_max~{{t_max}}.tsv"
    wildcard_constraints:
        L=r"[0-9.]+",
        N=r"\d+",
        seed=r"\d+",
        thermostat="timescale|scaling|none",
    params:
        engine=ENGINE_ID,
    threads: int(PAPER_CHECK["run"].get("threads", 2))
    priority: lambda wildcards: int(round(10 * float(wildcards.t_max)))  # the longest first
    conda:
        "../envs/spinodal.yaml"
    shell:
        "python -m spinodal.cli run {input.config} --ic {input.glass} --out {output}"
        " --threads {threads} > {log} 2>&1"


rule paper_check_reduce:
    input:
        runs=lambda w: pc_runs(w.variant, w.part),
    output:
        f"{PC_DIR}/{{part}}/variant~{{variant}}/study.nc",
    wildcard_constraints:
        part="|".join(PC_PARTS),
    params:
        code=command_code("spinodal.analysis.study"),
    log:
        f"results/logs/paper_check/{{part}}/variant~{{variant}}/reduce.log",
    localrule: True
    conda:
        "../envs/spinodal.yaml"
    shell:
        "python -m spinodal.cli reduce {input.runs} --out {output} > {log} 2>&1"


rule paper_check_table:
    input:
        study=f"{PC_DIR}/{{part}}/variant~{{variant}}/study.nc",
    output:
        md=f"{PC_DIR}/{{part}}/variant~{{variant}}/paper_check.md",
        csv=f"{PC_DIR}/{{part}}/variant~{{variant}}/paper_check.csv",
    wildcard_constraints:
        part="|".join(PC_PARTS),
    params:
        code=module_code("spinodal.validation.paper_check"),
    log:
        f"results/logs/paper_check/{{part}}/variant~{{variant}}/table.log",
    localrule: True
    conda:
        "../envs/spinodal.yaml"
    shell:
        "python -m spinodal.validation.paper_check --study {input.study} --out {output.md} > {log} 2>&1"


rule paper_check_figure:
    input:
        study=f"{PC_DIR}/check/variant~{PC_CHECK}/study.nc",
    output:
        pdf=f"{PC_DIR}/check/figures/{{figure}}.pdf",
        png=f"{PC_DIR}/check/figures/{{figure}}.png",
    wildcard_constraints:
        figure="|".join(PC_FIGURES),
    params:
        code=command_code("spinodal.paper.figures"),
    log:
        f"results/logs/paper_check/figures/{{figure}}.log",
    localrule: True
    conda:
        "../envs/spinodal.yaml"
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
    log:
        "results/logs/paper_check/docs.log",
    params:
        docs=lambda w, output: str(Path(output.table).parent),
    localrule: True
    conda:
        "../envs/spinodal.yaml"
    shell:
        "(cp {input.table} {output.table} && cp {input.csv} {output.csv}"
        " && for f in {input.figures}; do cp $f {params.docs}/; done) > {log} 2>&1"


rule model_study:
    input:
        tables=expand(
            f"{PC_DIR}/model_study/variant~{{variant}}/paper_check.csv", variant=PC_VARIANTS
        ),
    output:
        f"{PC_DOCS}/model_study.md",
    params:
        code=module_code("spinodal.validation.paper_check"),
        variants=" ".join(
            f"{v}={PC_DIR}/model_study/variant~{v}/paper_check.csv" for v in PC_VARIANTS
        ),
        config=PC_CONFIG,
    log:
        "results/logs/paper_check/model_study.log",
    localrule: True
    conda:
        "../envs/spinodal.yaml"
    shell:
        "python -m spinodal.validation.paper_check --combine {params.variants}"
        " --variants-config {params.config} --out {output} > {log} 2>&1"


# The check over the whole grid in a small box at the paper's h (`grid_check` of
# config/paper_check.yaml), with the box comparison against the check at L = 1 as
# published (PC_PUBLISHED_CHECK).
if PC_GRID_CHECK is not None:

    rule paper_check_grid:
        input:
            table=f"{PC_DIR}/grid_check/variant~{PC_GRID_CHECK}/paper_check.md",
            csv=f"{PC_DIR}/grid_check/variant~{PC_GRID_CHECK}/paper_check.csv",
            reference=PC_PUBLISHED_CHECK,
        output:
            table=f"{PC_DOCS}/grid_check.md",
            csv=f"{PC_DOCS}/grid_check.csv",
            boxes=f"{PC_DOCS}/box_comparison.md",
        params:
            code=module_code("spinodal.validation.box_comparison"),
            small_box=pc_resolution("grid_check")[0],
            large_box=pc_resolution("check")[0],
        log:
            "results/logs/paper_check/grid_check.log",
        localrule: True
        conda:
            "../envs/spinodal.yaml"
        shell:
            "(cp {input.table} {output.table} && cp {input.csv} {output.csv}"
            " && python -m spinodal.validation.box_comparison --small {input.csv}"
            " --large {input.reference} --small-box {params.small_box}"
            " --large-box {params.large_box} --out {output.boxes}) > {log} 2>&1"
