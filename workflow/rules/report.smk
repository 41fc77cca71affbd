# The index page: reports/index.html links every report under reports/. Included last, so its
# input (every target the other rule files registered in TARGETS) is complete; the index is
# registered last, which puts it in `rule all`.
from sightline.adapters import index as index_adapter

INDEX_HTML = f"{REPORTS}/index.html"


rule index:
    input:
        lambda wildcards: sorted(set(all_targets()) - {INDEX_HTML}),
    output:
        INDEX_HTML,
    log:
        f"{INTER}/logs/report/index.log",
    params:
        failed_sessions=lambda wildcards: failed_sessions(),
        simulated_sessions=lambda wildcards: simulated_sessions(),
    run:
        index_adapter.run(input, output, params, log)


TARGETS.append(INDEX_HTML)
