# Every run of the study reduced into one xarray dataset (spinodal.analysis.study).


rule reduce:
    input:
        runs=RUNS,
    output:
        STUDY,
    log:
        "results/logs/reduce.log",
    benchmark:
        "results/benchmarks/reduce.tsv"
    params:
        code=command_code("spinodal.analysis.study"),
    conda:
        "../envs/spinodal.yaml"
    shell:
        "python -m spinodal.cli reduce {input.runs} --out {output} > {log} 2>&1"
