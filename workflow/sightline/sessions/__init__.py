"""Sessions: discovery of ``raw/<session>/session.yaml``, its validation, and the config as
one session sees it (``config.yaml`` with the session's ``params:``).

Modules: :mod:`.discovery` (``Session``, ``discover_sessions``, ``session_config``) and
:mod:`.checks` (the early checks of a field test against the other sessions and the config:
calibration references, magnetic declination).
"""
