"""Field-test simulator: true motion, phone sensor models, GPS, Sensor Fusion app logs.

``simulate_session(load_scenario(path), outdir, truth_path)`` writes one session folder
(``session.yaml`` + one log per observer) and its truth file (kept outside the folder).
See :mod:`sightline.simulate.scenario` for the scenario format and ``defaults.yaml`` for the
error magnitudes and their sources in the reference report.
"""

from sightline.simulate.scenario import load_defaults, load_scenario, validate_scenario
from sightline.simulate.session import simulate_recording, simulate_session

__all__ = [
    "load_defaults",
    "load_scenario",
    "simulate_recording",
    "simulate_session",
    "validate_scenario",
]
