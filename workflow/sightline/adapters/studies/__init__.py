"""Adapters of the studies family (``workflow/rules/studies.smk``): the zero-error validation
(report Sections 4.2, 4.3) and the Monte Carlo studies of Chapter 5 with the Cramer-Rao bound.

Every ``run_*`` takes Snakemake's ``(input, output, params, log)`` (outputs by name, see
``workflow/rules/studies.smk``): it runs an engine of :mod:`sightline.studies` with the rule's
parameters, writes the Parquet twin with provenance and the CSV, draws the figures and writes
the page under ``reports/simulations/`` (``reports/validation/`` for the zero-error checks).

Modules: :mod:`.mc2d` (Sections 5.1.1-5.1.3), :mod:`.mc3d` (5.2.1-5.2.3), :mod:`.bounds`
(covariance mapping, efficiency), :mod:`.zero_error` (4.2, 4.3), :mod:`.writing` (the shared
writers and the runner of single-frame studies), :mod:`.outputs` (the output names the rule file
needs at planning time). One module per group of rules, so that each rule's code fingerprint
names only what it runs.
"""
