"""``python -m spacebot.apps.cli``: the ``spacebot`` command."""

from spacebot.apps.cli import main

raise SystemExit(main())
