"""Calibration (report Section 4.1): NaN fill, Butterworth pre-filters, the magnetometer
ellipsoid fit (hard and soft iron), gyroscope bias, and the calibrated streams of one observer
on one time grid (:mod:`.streams`)."""
