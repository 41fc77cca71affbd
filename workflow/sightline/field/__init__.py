"""Field tests (report Chapter 6): pose (:mod:`.pose`), pairing of observers
(:mod:`.pairing`), session intersection (:mod:`.intersect`), error metrics
(:mod:`.metrics`), GPS on a surveyed marker (:mod:`.gps_static`); the session values the
stages read (:mod:`.session`), the report tables (:mod:`.tables`), what the figures draw
(:mod:`.scene`), the figures (:mod:`.figures`) and the pages (:mod:`.pages`, wording in
``prose.yaml``)."""
