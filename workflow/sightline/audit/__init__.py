"""``sightline audit``: the lineage of any result, checked against today's files, config and code.

:mod:`sightline.audit.lineage` walks from a file's provenance record (:mod:`sightline.records`)
to the records of its inputs, down to the sources (raw logs, ``session.yaml``, data files),
rehashing every file once, and gives each node a verdict: ``ok``, ``stale``, ``altered`` or
``missing``; :mod:`sightline.audit.today` is what the session, the config and the code say
today; :mod:`sightline.audit.render` prints the tree or JSON; :mod:`sightline.audit.rebuild`
rebuilds a lineage in a temporary folder and compares.
"""
