# The pages of docs/ that the workflow generates, and the targets that publish them.
#
# Every page is generated whole into results/docs/<page>/ by the rule that makes it (the
# study page below, `accuracy`, `paper_check`, `model_study`, `resolution_sweep`); no rule but `publish_page`
# writes into the tracked docs/. Publishing copies a page's files to docs/<page>/:
#
#   snakemake --cores 2 publish_study          # docs/study/: the figures and tables
#   snakemake --cores 2 publish_accuracy       # docs/accuracy/ (runs `accuracy` if needed)
#   snakemake --cores 2 publish_paper_check    # docs/paper_check/ (hours at paper scale)
#   snakemake --cores 2 publish_model_study    # docs/paper_check/model_study.md
#   snakemake --cores 2 publish_paper_check_grid  # docs/paper_check/grid_check.md, box_comparison.md
#   snakemake --cores 2 publish_resolution     # docs/resolution/: the resolution sweep
#   snakemake --cores 2 publish_docs           # all six

STUDY_PAGE = f"{PAGES}/study"


rule study_page:
    input:
        figures=expand("results/figures/{name}.png", name=FIGURES),
        tables=expand("results/tables/{name}.md", name=TABLES),
    output:
        figures=expand(f"{STUDY_PAGE}/{{name}}.png", name=FIGURES),
        tables=expand(f"{STUDY_PAGE}/{{name}}.md", name=TABLES),
    log:
        "results/logs/docs/study.log",
    params:
        page=lambda wildcards, output: str(Path(output.figures[0]).parent),
    conda:
        "../envs/spinodal.yaml"
    shell:
        "cp {input.figures} {input.tables} {params.page}/ > {log} 2>&1"


# Each publishing target: the files of docs/ it writes (from the same path in PAGES).
DOC_PAGES = {
    "study": published(rules.study_page.output),
    "accuracy": published(rules.accuracy.output),
    "paper_check": published(rules.paper_check.output),
    "model_study": published(rules.model_study.output),
    "resolution": published(rules.resolution_page.output),
}
if PC_GRID_CHECK is not None:
    DOC_PAGES["paper_check_grid"] = published(rules.paper_check_grid.output)


rule publish_page:
    input:
        f"{PAGES}/{{page}}/{{name}}",
    output:
        "docs/{page}/{name}",
    log:
        "results/logs/docs/publish/{page}/{name}.log",
    wildcard_constraints:
        page="study|accuracy|paper_check|resolution",
        name=r"[^/]+",
    localrule: True
    conda:
        "../envs/spinodal.yaml"
    shell:
        "cp {input} {output} > {log} 2>&1"


for page in DOC_PAGES:

    rule:
        name:
            f"publish_{page}"
        input:
            DOC_PAGES[page],
        localrule: True


rule publish_docs:
    input:
        [f for files in DOC_PAGES.values() for f in files],
