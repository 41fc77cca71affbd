"""Thin adapters between Snakemake rules and the pure package functions.

Each stage family has a module here. A rule's ``run:`` block calls one function with the
rule's ``input``, ``output``, ``params``, ``wildcards`` and ``log``; the adapter reads the
files, calls pure functions with plain values and frames, and writes the artifacts with
their provenance (``sightline.provenance``). Nothing here reads the Snakemake ``config``.
"""
