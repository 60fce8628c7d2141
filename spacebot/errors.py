"""The spacebot exception hierarchy: every error says what was wrong and how to fix it."""

from __future__ import annotations


class SpacebotError(Exception):
    """Base class of every error spacebot raises on purpose."""


class URDFError(SpacebotError):
    """A URDF file is missing, malformed, or lacks what spacebot needs."""


class JointNotFound(URDFError):
    """A named joint is not in the model; the message lists the joints that are."""


class FrameNotFound(URDFError):
    """A named frame is not in the model; the message lists the frames that are."""


class ParameterError(SpacebotError, ValueError):
    """A physical parameter or configuration value is out of its allowed range."""


class StateError(SpacebotError, ValueError):
    """A configuration or velocity vector is malformed (wrong size, NaN, infinite)."""


class TrialFileError(SpacebotError):
    """A trial log (``.npz``) is missing, truncated, corrupt or not a spacebot log; the message names the file."""


class OutputPathError(SpacebotError):
    """An output location cannot be written; the message names the path and what to do."""
