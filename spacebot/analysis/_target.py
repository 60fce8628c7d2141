"""A bar judged on a figure: the result type of the gain map's targets (:func:`spacebot.analysis.gain_map.gain_map_targets`).

The project's acceptance bars live in its test suite (``tests/acceptance/``); this type stays in the package only
as long as the gain map's targets do.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class TargetResult:
    """A target judged: ``holds`` True / False, None when its figure is undefined; ``figure`` as printed; ``value``
    the figure judged and ``bound`` its bar (SI units)."""

    name: str
    holds: bool | None
    figure: str
    value: float
    bound: float
