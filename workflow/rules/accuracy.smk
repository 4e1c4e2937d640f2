# Work-precision sweeps (spinodal.validation.work_precision) and the stability map
# (spinodal.validation.stability) of the engine, and the target `accuracy` that makes
# their page: their figures and tables with an index, in results/docs/accuracy/ (the
# target `publish_accuracy` copies it to docs/accuracy/, rules/docs.smk):
#
#   nice -n 19 snakemake --cores 2 accuracy            # small budget: 8-11 min of 2 cores
#   snakemake --report results/accuracy.html accuracy  # the report of these figures
#
# Not part of `all`. The budget is the config key accuracy.budget (small or full). Each
# sweep takes accuracy.jobs cores (one thread per run), so with --cores 2 the two run one
# after the other and their timings do not disturb each other. The glasses are cached
# beside the results (results/accuracy/glasses, results/stability/glasses). Paths and
# commands: common.smk.


rule work_precision:
    output:
        csv=f"{ACCURACY_DIR}/work_precision.csv",
        series=f"{ACCURACY_DIR}/study_timeseries.csv",
        tables=[work_precision_file(p, "csv") for p in ACCURACY_PROBLEMS],
        pdfs=[work_precision_file(p, "pdf") for p in ACCURACY_PROBLEMS],
        **{
            f"png_{problem}": report(
                work_precision_file(problem, "png"),
                caption="../report/work_precision.rst",
                category="Accuracy",
                subcategory="Work precision",
                labels={"problem": problem},
            )
            for problem in ACCURACY_PROBLEMS
        },
        # The glasses of the sweeps (made by this engine: remade with the sweep).
        glasses=directory(ACCURACY_GLASSES),
    log:
        f"results/logs/accuracy/budget~{ACCURACY['budget']}/work_precision.log",
    benchmark:
        f"results/benchmarks/accuracy/budget~{ACCURACY['budget']}/work_precision.tsv"
    params:
        engine=ENGINE_ID,
        code=module_code("spinodal.validation.work_precision"),
    threads: ACCURACY["jobs"]
    resources:
        runtime=ACCURACY_RUNTIME,
    conda:
        "../envs/spinodal.yaml"
    shell:
        accuracy_commands("{threads}")["work_precision"] + " > {log} 2>&1"


rule stability_map:
    output:
        csv=f"{STABILITY_DIR}/stability.csv",
        pdf=f"{STABILITY_DIR}/stability_map.pdf",
        png=report(
            f"{STABILITY_DIR}/stability_map.png",
            caption="../report/stability.rst",
            category="Accuracy",
            subcategory="Stability",
            labels={"figure": "stability map"},
        ),
        glasses=directory(STABILITY_GLASSES),
    log:
        f"results/logs/stability/budget~{ACCURACY['stability_budget']}/stability_map.log",
    benchmark:
        f"results/benchmarks/stability/budget~{ACCURACY['stability_budget']}/stability_map.tsv"
    params:
        engine=ENGINE_ID,
        code=module_code("spinodal.validation.stability"),
    threads: ACCURACY["jobs"]
    resources:
        runtime=ACCURACY_RUNTIME,
    conda:
        "../envs/spinodal.yaml"
    shell:
        accuracy_commands("{threads}")["stability_map"] + " > {log} 2>&1"


rule accuracy:
    input:
        figures=ACCURACY_DOC_FIGURES,
        tables=ACCURACY_DOC_TABLES,
    output:
        figures=[f"{DOCS_ACCURACY}/{Path(f).name}" for f in ACCURACY_DOC_FIGURES],
        tables=[f"{DOCS_ACCURACY}/{Path(f).name}" for f in ACCURACY_DOC_TABLES],
        index=f"{DOCS_ACCURACY}/index.md",
    log:
        "results/logs/accuracy/docs.log",
    params:
        budget=ACCURACY["budget"],
        jobs=ACCURACY["jobs"],
        cost=ACCURACY["cost"],
        commands=accuracy_commands(ACCURACY["jobs"]),
    conda:
        "../envs/spinodal.yaml"
    script:
        "../scripts/accuracy_docs.py"
