"""The documentation site covers the package: every public module has an API page, every page is in the nav.

The site itself is built warning-free (``mkdocs build --strict``) by CI, with the notebooks executed.
"""

from __future__ import annotations

import pkgutil
import re

import spacebot
from tests.conftest import ROOT

DOCS = ROOT / "docs"


def _public_modules() -> list[str]:
    return [
        m.name
        for m in pkgutil.walk_packages(spacebot.__path__, "spacebot.")
        if not any(part.startswith("_") for part in m.name.split(".")[1:])
    ]


def _documented() -> set[str]:
    found: set[str] = set()
    for page in (DOCS / "api").glob("*.md"):
        found |= set(re.findall(r"^::: (spacebot[\w.]*)$", page.read_text(encoding="utf-8"), re.MULTILINE))
    return found


def test_every_public_module_has_an_api_page() -> None:
    missing = sorted(set(_public_modules()) - _documented())
    assert not missing, f"add these modules to a page of docs/api/: {missing}"


def test_every_api_entry_names_a_module_that_exists() -> None:
    stale = sorted(_documented() - {*_public_modules(), "spacebot"})
    assert not stale, f"docs/api/ names modules that no longer exist: {stale}"


def test_the_api_index_lists_what_spacebot_exports() -> None:
    text = (DOCS / "api" / "index.md").read_text(encoding="utf-8")
    listed = re.findall(r"^- `spacebot\.(\w+)`$", text, re.MULTILINE)
    assert listed == list(spacebot.__all__)


def test_every_page_is_in_the_nav() -> None:
    import yaml

    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8").replace("!!python", "#"))

    def pages(nav: object) -> list[str]:
        if isinstance(nav, str):
            return [nav]
        if isinstance(nav, list):
            return [p for item in nav for p in pages(item)]
        if isinstance(nav, dict):
            return [p for value in nav.values() for p in pages(value)]
        return []

    in_nav = set(pages(config["nav"]))
    on_disk = {p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md")}
    on_disk |= {f"notebooks/{p.name}" for p in (ROOT / "notebooks").glob("*.ipynb")}
    assert on_disk <= in_nav, f"pages not in mkdocs.yml's nav: {sorted(on_disk - in_nav)}"
    assert in_nav <= on_disk, f"nav entries with no page: {sorted(in_nav - on_disk)}"
