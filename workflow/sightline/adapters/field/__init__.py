"""Rule adapters of the field-test family (``workflow/rules/field.smk``), one module per rule
so that each rule's code fingerprint names only what it runs: :mod:`.pose`, :mod:`.pair`,
:mod:`.intersect`; ``field_metrics``, ``field_summary`` and ``gps_static`` in :mod:`.reports`.

Nothing here reads the Snakemake config: every value arrives through ``params``; the domain
code is in :mod:`sightline.field`. The rule file's input and params helpers are in
:mod:`sightline.field.session` (light: planning the DAG imports no numerical library).
"""
