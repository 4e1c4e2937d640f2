# The paper's Figs. 1-9 from the study dataset (Fig. 1 also reads the runs' snapshots),
# each as PDF and PNG; the PNG goes into the report with its caption (report/figN.rst).

for figure in FIGURES:

    rule:
        name:
            f"figure_{figure}"
        localrule: True
        input:
            study=STUDY,
            runs=FIG1_RUNS if figure == "fig1" else [],
        output:
            pdf=f"results/figures/{figure}.pdf",
            png=report(
                f"results/figures/{figure}.png",
                caption=f"../report/{figure}.rst",
                category="Figures",
                labels={"figure": figure},
            ),
        log:
            f"results/logs/figures/{figure}.log",
        benchmark:
            f"results/benchmarks/figures/{figure}.tsv"
        params:
            name=figure,
            T0=FIG_T0,
            code=command_code("spinodal.paper.figures"),
        conda:
            "../envs/spinodal.yaml"
        shell:
            "python -m spinodal.cli figure {params.name} --study {input.study}"
            " --runs {input.runs} --T0 {params.T0} --out {output.pdf} > {log} 2>&1"
