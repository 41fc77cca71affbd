"""Monte Carlo studies of the intersection algorithms (report Chapter 5) and beyond.

Every engine is a pure function of its parameters (its config section, a frozen dataclass of
:mod:`sightline.settings.studies` such as ``Mc2dStatic``) that returns polars frames; draws are
vectorised over iterations (no Python loop over draws) from a ``numpy.random.Generator`` seeded
from the parameters, so results are identical for the same seed. Within one study the same
standard-normal draws are reused for every configuration (common random numbers): each
configuration is still an exact Monte Carlo of ``iterations`` draws, and differences between
configurations (biases, shares, optimum angles) are far less noisy than with independent draws.

Modules: :mod:`.common` (closed-form estimators, statistics, intervals), :mod:`.kernels`
(the compiled Monte Carlo kernels), :mod:`.mc2d` (Sections 5.1.1-5.1.4), :mod:`.mc3d`
(Sections 5.2.1-5.2.3 and the 3-D covariance mapping), :mod:`.efficiency` (weighted least
squares against the Cramer-Rao bound), :mod:`.zero_error` (the zero-error validation of
Sections 4.2 and 4.3), :mod:`.plots` (one figure each), :mod:`.figures` (each study's figure
set), :mod:`.pages` (what each study page shows); the pages' wording is in ``prose.yaml``.
"""
