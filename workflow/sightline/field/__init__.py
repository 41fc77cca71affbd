"""Field tests (report Chapter 6): pose (:mod:`.pose`), pairing of observers
(:mod:`.pairing`), session intersection (:mod:`.intersect`), error metrics
(:mod:`.metrics`), GPS on a surveyed marker (:mod:`.gps_static`) and their figures
(:mod:`.figures`)."""
