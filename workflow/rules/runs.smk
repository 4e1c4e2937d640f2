# One simulation per point of the grid: its run configuration (generated from the study
# config, so the run depends on it) and the run itself (rerun by another engine: ENGINE_ID).


rule run_config:
    output:
        "results/runs/L~{L}/N~{N}/ngb~{ngb}/dt~{dt}/sigma~{sigma}/seed~{seed}/T0~{T0}/thermostat~{thermostat}/tau~{tau}/config.yaml",
    log:
        "results/logs/runs/L~{L}/N~{N}/ngb~{ngb}/dt~{dt}/sigma~{sigma}/seed~{seed}/T0~{T0}/thermostat~{thermostat}/tau~{tau}/config.log",
    wildcard_constraints:
        L=r"[0-9.]+",
        N=r"\d+",
        ngb=r"\d+",
        seed=r"\d+",
        thermostat="timescale|scaling|none",
        sigma=r"glass|[0-9.e+-]+",
    params:
        yaml=lambda wildcards: run_config_yaml(wildcards),
    conda:
        "../envs/spinodal.yaml"
    shell:
        "printf '%s' {params.yaml:q} > {output} 2> {log}"


rule run:
    input:
        config="results/runs/L~{L}/N~{N}/ngb~{ngb}/dt~{dt}/sigma~{sigma}/seed~{seed}/T0~{T0}/thermostat~{thermostat}/tau~{tau}/config.yaml",
        glass="results/glass/L~{L}/N~{N}/ngb~{ngb}/seed~{seed}/glass.nc",
    output:
        "results/runs/L~{L}/N~{N}/ngb~{ngb}/dt~{dt}/sigma~{sigma}/seed~{seed}/T0~{T0}/thermostat~{thermostat}/tau~{tau}/run.nc",
    log:
        "results/logs/runs/L~{L}/N~{N}/ngb~{ngb}/dt~{dt}/sigma~{sigma}/seed~{seed}/T0~{T0}/thermostat~{thermostat}/tau~{tau}/run.log",
    benchmark:
        "results/benchmarks/runs/L~{L}/N~{N}/ngb~{ngb}/dt~{dt}/sigma~{sigma}/seed~{seed}/T0~{T0}/thermostat~{thermostat}/tau~{tau}/run.tsv"
    wildcard_constraints:
        L=r"[0-9.]+",
        N=r"\d+",
        ngb=r"\d+",
        seed=r"\d+",
        thermostat="timescale|scaling|none",
        sigma=r"glass|[0-9.e+-]+",
    params:
        engine=ENGINE_ID,
    threads: config["threads"]["run"]
    priority: run_priority
    resources:
        **RUN_MPI_RESOURCES,
    conda:
        "../envs/spinodal.yaml"
    shell:
        RUN_SHELL
