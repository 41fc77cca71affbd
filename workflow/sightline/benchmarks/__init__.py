"""Benchmarks of the fusion methods against public data with ground truth."""
