"""Calibration (report Section 4.1).

* :mod:`.filters`: NaN fill by the last valid value, the Butterworth pre-filters;
* :mod:`.magnetometer`: the ellipsoid fit of a sweep (hard and soft iron) and its correction;
* :mod:`.gyroscope`: still spans, gyroscope bias and integrated drift;
* :mod:`.streams`: the calibrated streams of one observer on one time grid;
* :mod:`.reports`: the tables, figures and notes of the calibration pages;
* :mod:`.sessions`: which calibration sessions a field test names.
"""

from sightline.errors import SightlineError


class CalibrationError(SightlineError):
    """A stream cannot be filtered or calibrated as configured (message names what and why)."""
