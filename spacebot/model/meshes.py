"""Where the meshes of a robot's URDF are: the ``package://example-robot-data/...`` URIs of the composed
servicers' arms, resolved in the installed example-robot-data package (no yourdfpy: the viewer uses this)."""

from __future__ import annotations

import importlib.metadata
from functools import lru_cache
from pathlib import Path

from spacebot.errors import URDFError

PACKAGE_PREFIX = "package://example-robot-data/"
"""The URI prefix of the arms' meshes in the composed URDFs."""


def example_robot_data_share() -> Path:
    """The folder that holds ``example-robot-data/robots/...`` (the ``package://`` root), from the installed package.

    Raises:
        URDFError: example-robot-data is not installed (``pip install example-robot-data``).
    """
    return _share_dir()


@lru_cache(maxsize=1)
def _share_dir() -> Path:
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        raise URDFError(
            "example-robot-data is not installed; `pip install example-robot-data` ships the arms"
        ) from None
    for f in dist.files or ():
        parts = Path(str(f)).parts
        if len(parts) >= 3 and parts[-2:] == ("example-robot-data", "package.xml"):
            share = Path(str(dist.locate_file(f))).resolve().parent.parent
            if (share / "example-robot-data" / "robots").is_dir():
                return share
    raise URDFError(f"cannot find the robots folder in the installed example-robot-data {dist.version}")


def resolve_mesh_path(filename: str) -> Path:
    """The file a mesh URI of the composed URDF names (``package://example-robot-data/...`` or a path)."""
    if filename.startswith(PACKAGE_PREFIX):
        return example_robot_data_share() / "example-robot-data" / filename.removeprefix(PACKAGE_PREFIX)
    if filename.startswith("package://"):
        raise URDFError(f"mesh {filename!r} is in a package other than example-robot-data; cannot resolve it")
    return Path(filename.removeprefix("file://"))
