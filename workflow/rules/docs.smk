# The pages of docs/ that the workflow generates, and the targets that publish them.
#
# Every page is generated whole into results/docs/<page>/ by the rule that makes it (the
# study page below, `accuracy`, `paper_check`, `model_study`); no rule but `publish_page`
# writes into the tracked docs/. Publishing copies a page's files to docs/<page>/:
#
#   snakemake --cores 2 publish_study          # docs/study/: the figures and tables
#   snakemake --cores 2 publish_accuracy       # docs/accuracy/ (runs `accuracy` if needed)
#   snakemake --cores 2 publish_paper_check    # docs/paper_check/ (hours at paper scale)
#   snakemake --cores 2 publish_model_study    # docs/paper_check/model_study.md
#   snakemake --cores 2 publish_docs           # all four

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
        page=STUDY_PAGE,
    shell:
        "cp {input.figures} {input.tables} {params.page}/ > {log} 2>&1"


# Each publishing target: the files of docs/ it writes (from the same path in PAGES).
DOC_PAGES = {
    "study": rules.study_page.output,
    "accuracy": rules.accuracy.output,
    "paper_check": rules.paper_check.output,
    "model_study": rules.model_study.output,
}


def published(page):
    """The docs/ files of one page: the page's files under docs/ instead of PAGES."""
    return ["docs/" + str(Path(f).relative_to(PAGES)) for f in DOC_PAGES[page]]


rule publish_page:
    input:
        f"{PAGES}/{{page}}/{{name}}",
    output:
        "docs/{page}/{name}",
    wildcard_constraints:
        page="study|accuracy|paper_check",
        name=r"[^/]+",
    localrule: True
    shell:
        "cp {input} {output}"


for page in DOC_PAGES:

    rule:
        name:
            f"publish_{page}"
        input:
            published(page),
        localrule: True


rule publish_docs:
    input:
        [f for page in DOC_PAGES for f in published(page)],
