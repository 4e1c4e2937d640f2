# Tables I and II from the study dataset, as CSV, Markdown and HTML (the HTML goes into
# the report with its caption, report/tableN.rst).

for table in TABLES:

    rule:
        name:
            f"table_{table}"
        localrule: True
        input:
            study=STUDY,
        output:
            csv=f"results/tables/{table}.csv",
            md=f"results/tables/{table}.md",
            html=report(
                f"results/tables/{table}.html",
                caption=f"../report/{table}.rst",
                category="Tables",
                labels={"table": table},
            ),
        log:
            f"results/logs/tables/{table}.log",
        benchmark:
            f"results/benchmarks/tables/{table}.tsv"
        params:
            name=table,
            code=command_code("spinodal.paper.tables"),
        conda:
            "../envs/spinodal.yaml"
        shell:
            "python -m spinodal.cli table {params.name} --study {input.study}"
            " --out {output.csv} > {log} 2>&1"
