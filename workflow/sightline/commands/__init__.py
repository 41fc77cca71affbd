"""Sub-commands of the ``sightline`` CLI (see ``sightline.cli``)."""
