"""Where the meshes of a robot's URDF are: the ``package://example-robot-data/...`` URIs of the composed
servicers' arms, resolved in the installed example-robot-data package (no yourdfpy: the viewer uses this).

:func:`resolve_mesh_path` serves the URDFs spacebot writes itself; a URDF from elsewhere (the one a trial log
carries) goes through :func:`with_trusted_meshes`: only ``package://`` files inside the known robot packages.
"""

from __future__ import annotations

import importlib.metadata
import re
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from xml.etree import ElementTree

from spacebot.errors import URDFError
from spacebot.model.robot import URDF_DIR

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


class UntrustedMeshError(URDFError):
    """A URDF from elsewhere (a trial log, a file to view) names a file outside the known robot packages."""


PROJECT_PACKAGE = "spacebot"
"""``package://spacebot/...`` names a file under the committed robot descriptions' folder (``urdf/``)."""


def trusted_mesh_roots() -> dict[str, Path]:
    """The packages a viewed URDF may take files from, by the name its ``package://NAME/`` URIs use: the
    installed example-robot-data (the servicers' arms), and spacebot's own robot descriptions."""
    roots = {PROJECT_PACKAGE: URDF_DIR.resolve()}
    try:
        roots["example-robot-data"] = (example_robot_data_share() / "example-robot-data").resolve()
    except URDFError:
        pass  # not installed: its URIs are refused, saying so
    return roots


def resolve_trusted_mesh(uri: str, roots: Mapping[str, Path] | None = None) -> Path:
    """The file a mesh URI of a URDF from elsewhere names, if it is one of the known packages' files.

    Only ``package://NAME/PATH`` is accepted, NAME a package of :func:`trusted_mesh_roots` and PATH a file
    inside it after symbolic links and ``..`` are resolved. A trial log carries the URDF it was simulated
    with, and a log is data from elsewhere: an absolute path, ``file://`` or a relative path could make a
    viewer read, serve or embed any local file.

    Raises:
        UntrustedMeshError: any other URI; the message names it and what is accepted.
    """
    roots = trusted_mesh_roots() if roots is None else roots
    accepted = f"accepted: package://NAME/... with NAME one of {', '.join(sorted(roots))}"
    if not uri.startswith("package://"):
        raise UntrustedMeshError(
            f"the URDF names the file {uri!r}, not a package:// URI inside a known robot package; a URDF from "
            f"a log or another machine may not read local files ({accepted})"
        )
    name, _, rest = uri.removeprefix("package://").partition("/")
    if name not in roots:
        missing = " (example-robot-data is not installed)" if name == "example-robot-data" else ""
        raise UntrustedMeshError(f"the URDF names {uri!r} in the unknown package {name!r}{missing}; {accepted}")
    root = roots[name]
    path = (root / rest).resolve()
    if not path.is_relative_to(root):
        raise UntrustedMeshError(
            f"the URDF names {uri!r}, which leads out of the package {name!r} ({root}); {accepted}"
        )
    if not path.is_file():
        raise UntrustedMeshError(f"the URDF names {uri!r}, which is not a file of the package {name!r} ({path})")
    return path


_FILENAME_ATTRIBUTE = re.compile(r"""(\bfilename\s*=\s*)(["'])(.*?)\2""", re.DOTALL)


def with_trusted_meshes(urdf_text: str) -> str:
    """``urdf_text`` with every ``filename`` (meshes, textures) checked by :func:`resolve_trusted_mesh` and
    replaced by the absolute path of the file it names: Pinocchio then loads exactly the files checked.

    Raises:
        UntrustedMeshError: a file outside the known packages, or a ``filename`` written with XML character
            references (not accepted: what is checked must be what the parser reads).
        URDFError: the text is not XML.
    """
    try:
        root = ElementTree.fromstring(urdf_text)
    except ElementTree.ParseError as exc:
        raise URDFError(f"the URDF is not well-formed XML: {exc}") from None
    roots = trusted_mesh_roots()
    checked = {
        uri: str(resolve_trusted_mesh(uri, roots))
        for element in root.iter()
        if (uri := element.get("filename")) is not None
    }

    def replace(match: re.Match[str]) -> str:
        uri = match.group(3)
        if uri not in checked:
            raise UntrustedMeshError(
                f"the URDF names the file {uri!r} in a form that cannot be checked (XML character references "
                "or a filename outside an element); write it plainly as package://NAME/..."
            )
        return f"{match.group(1)}{match.group(2)}{checked[uri]}{match.group(2)}"

    return _FILENAME_ATTRIBUTE.sub(replace, urdf_text)
