"""Output names of the studies whose count depends on the config (for ``studies.smk``)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from sightline.settings.studies import Studies


def study_outputs(reports_dir: str, studies: Mapping[str, Any]) -> dict[str, list[str]]:
    """Figure file names of the studies whose count depends on the config (for the rules).

    ``studies`` is the config's ``studies`` mapping (read as :class:`Studies`).
    """
    cfg = Studies.from_mapping(studies, "studies")
    sim = f"{reports_dir}/simulations"
    return {
        "mc3d_static": [
            f"{sim}/mc3d_static_scenario{s.name}.png" for s in cfg.mc3d_static.scenarios
        ],
        "mc3d_noise_sweep": [f"{sim}/mc3d_noise_{s}.png" for s in cfg.mc3d_noise_sweep.sweeps],
    }
