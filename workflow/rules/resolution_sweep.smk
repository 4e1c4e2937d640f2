# The resolution sweep (config/resolution_sweep.yaml): the fidelity score and the cost of
# the score's couplings at each resolution -> results/resolution/frontier.{csv,md,png}.
# Its runs go through the study's rules (rules/runs.smk, rules/glass.smk).

rule sweep_reduce:
    input:
        runs=sweep_runs,
    output:
        f"{SWEEP_DIR}/L~{{L}}/N~{{N}}/ngb~{{ngb}}/dt~{{dt}}/sigma~{{sigma}}/study.nc",
    log:
        f"results/logs/resolution/L~{{L}}/N~{{N}}/ngb~{{ngb}}/dt~{{dt}}/sigma~{{sigma}}/reduce.log",
    wildcard_constraints:
        L=r"[0-9.]+",
        N=r"\d+",
        ngb=r"\d+",
        sigma=r"glass|[0-9.e+-]+",
    params:
        code=command_code("spinodal.analysis.study"),
    conda:
        "../envs/spinodal.yaml"
    shell:
        "python -m spinodal.cli reduce {input.runs} --out {output} > {log} 2>&1"


rule resolution_sweep:
    input:
        [f"{SWEEP_DIR}/{point}/study.nc" for point in SWEEP_POINTS],
    output:
        csv=f"{SWEEP_DIR}/frontier.csv",
        md=f"{SWEEP_DIR}/frontier.md",
        png=f"{SWEEP_DIR}/frontier.png",
    log:
        "results/logs/resolution/frontier.log",
    params:
        code=module_code("spinodal.paper.frontier"),
    conda:
        "../envs/spinodal.yaml"
    shell:
        "python -m spinodal.paper.frontier {input} --out {output.csv} > {log} 2>&1"


rule resolution_page:
    input:
        rules.resolution_sweep.output,
    output:
        [f"{PAGES}/resolution/frontier.{ext}" for ext in ("csv", "md", "png")],
    log:
        "results/logs/docs/resolution.log",
    params:
        page=lambda wildcards, output: str(Path(output[0]).parent),
    localrule: True
    conda:
        "../envs/spinodal.yaml"
    shell:
        "cp {input} {params.page}/ > {log} 2>&1"
