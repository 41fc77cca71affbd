"""Validation of canonical streams: the pandera models (:mod:`.models`) and the stream checks
with their rejected rows and report (:mod:`.streams`)."""
