# The glass initial condition: once per resolution (box L, N, N_ngb) and seed.


rule glass:
    output:
        "results/glass/L~{L}/N~{N}/ngb~{ngb}/seed~{seed}/glass.nc",
    log:
        "results/logs/glass/L~{L}/N~{N}/ngb~{ngb}/seed~{seed}.log",
    benchmark:
        "results/benchmarks/glass/L~{L}/N~{N}/ngb~{ngb}/seed~{seed}.tsv"
    wildcard_constraints:
        L=r"[0-9.]+",
        N=r"\d+",
        ngb=r"\d+",
        seed=r"\d+",
    params:
        engine=ENGINE_ID,
    threads: config["threads"]["glass"]
    conda:
        "../envs/spinodal.yaml"
    shell:
        "python -m spinodal.cli glass --n {wildcards.N} --seed {wildcards.seed}"
        " --n-ngb {wildcards.ngb} --box-length {wildcards.L} --threads {threads} --out {output} > {log} 2>&1"
