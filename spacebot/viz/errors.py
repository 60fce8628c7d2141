"""The viewer's errors and warning."""

from __future__ import annotations

from spacebot.errors import SpacebotError


class ViewerError(SpacebotError):
    """The viewer could not start or could not be reached."""


class RobotMismatch(ViewerError):
    """A trial log and a URDF describe different robots."""


class ViewerWarning(UserWarning):
    """The viewer failed; what it was showing goes on without it (e.g. the trial)."""
