"""The Earth's magnetic field from the World Magnetic Model (via ``pygeomag``).

The model epoch is chosen from the date (WMM2010, WMM2015v2, WMM2020, WMM2025), so a 2018
recording uses WMM2015v2 as the phone would have at the time.
"""

from __future__ import annotations

import datetime as dt
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

_MODELS = (
    (2010.0, "wmm/WMM_2010.COF"),
    (2015.0, "wmm/WMM_2015v2.COF"),
    (2020.0, "wmm/WMM_2020.COF"),
    (2025.0, "wmm/WMM_2025.COF"),
)


class EarthField(NamedTuple):
    """Main field at one place and time."""

    declination_deg: float  # east of true north
    inclination_deg: float  # positive down
    intensity_uT: float  # total intensity
    enu_uT: NDArray[np.float64]  # (3,) field vector in ENU, microtesla


def decimal_year(date: str | dt.date) -> float:
    """Decimal year of an ISO date string or ``date``."""
    d = dt.date.fromisoformat(date) if isinstance(date, str) else date
    start = dt.date(d.year, 1, 1)
    days = (dt.date(d.year + 1, 1, 1) - start).days
    return d.year + (d - start).days / days


@lru_cache(maxsize=8)
def _model(coefficients: str):
    from pygeomag import GeoMag

    return GeoMag(coefficients_file=coefficients)


def model_file(date: str | dt.date) -> str:
    """The WMM coefficient file (under ``pygeomag``) of the epoch holding ``date``.

    Raises
    ------
    ValueError
        When the date is not a calendar date, or is outside 2010..2030 (no WMM coefficients
        shipped for it).
    """
    year = decimal_year(date)
    usable = [path for epoch, path in _MODELS if epoch <= year < epoch + 5.0]
    if not usable:
        raise ValueError(f"date {date}: outside the World Magnetic Model epochs 2010-2030")
    return usable[0]


def earth_field(lat_deg: float, lon_deg: float, alt_m: float, date: str | dt.date) -> EarthField:
    """WMM main field at a geodetic position and date.

    Raises
    ------
    ValueError
        As :func:`model_file`.
    """
    year = decimal_year(date)
    r = _model(model_file(date)).calculate(
        glat=lat_deg, glon=lon_deg, alt=alt_m / 1000.0, time=year
    )
    nt_to_ut = 1e-3
    enu = np.array([r.y, r.x, -r.z]) * nt_to_ut  # WMM: x north, y east, z down (nT)
    return EarthField(float(r.d), float(r.i), float(r.f) * nt_to_ut, enu)


def declination_deg(lat_deg: float, lon_deg: float, alt_m: float, date: str | dt.date) -> float:
    """Magnetic declination (degrees east of true north) from the WMM."""
    return earth_field(lat_deg, lon_deg, alt_m, date).declination_deg


#: Epoch of the model a date-less question uses (a plan: a test not yet recorded).
PLANNING_EPOCH = "2025-01-01"


def declination_uncertainty_deg(
    lat_deg: float, lon_deg: float, alt_m: float, date: str | dt.date | None = None
) -> float:
    """The World Magnetic Model's own 1-sigma uncertainty of the declination (deg) at a place
    and date: the error model of the WMM technical reports (commission error plus the crustal
    and disturbance fields the model leaves out; it grows where the horizontal intensity is
    small), as ``pygeomag`` evaluates it. About 0.35-0.38 deg at the bundled site. A date before
    the 2015 model (whose reports give no such model) uses the WMM2015 figures; ``date`` None
    uses :data:`PLANNING_EPOCH`.

    Raises
    ------
    ValueError
        As :func:`model_file`.
    """
    when = PLANNING_EPOCH if date is None else date
    year = decimal_year(when)
    path = model_file(when)
    if year < 2015.0:
        path, year = "wmm/WMM_2015v2.COF", 2015.0
    r = _model(path).calculate(glat=lat_deg, glon=lon_deg, alt=alt_m / 1000.0, time=year)
    return float(r.calculate_uncertainty().d)
