"""``python -m spacebot``: the ``spacebot`` command."""

from spacebot.apps.cli import main

raise SystemExit(main())
