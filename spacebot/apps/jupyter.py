"""The notebook switch: live views and wall-clock pacing in a live kernel, neither under test.

The notebooks in ``notebooks/`` run twice: by a person in Jupyter, who wants the MeshCat view and
trials paced to real time, and by the test suite (``tests/test_notebooks.py``), which sets
``SPACEBOT_HEADLESS=1`` and wants neither, and shorter sweeps. Notebooks ask this module instead
of testing the environment themselves (the pattern of underactuated's ``jupyter.py``)::

    from spacebot.apps.jupyter import live_viewer, pick

    gains = pick(normal=[0, 1, 2, 5, 10], quick=[0, 5])
    viewer = live_viewer([("simultaneous", view_model_of_robot(robot))])  # None under test
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any, TypeVar

HEADLESS_ENV = "SPACEBOT_HEADLESS"
"""Environment variable that turns the notebooks headless: "1", "true" or "yes"."""

T = TypeVar("T")


def headless() -> bool:
    """True when ``SPACEBOT_HEADLESS`` is set to 1/true/yes (the notebook tests set it)."""
    return os.environ.get(HEADLESS_ENV, "").strip().lower() in ("1", "true", "yes", "on")


def in_kernel() -> bool:
    """True inside a Jupyter (IPython) kernel."""
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    shell = get_ipython()
    return shell is not None and hasattr(shell, "kernel")


def running_as_notebook() -> bool:
    """True in a live kernel that is not under test: show viewers, pace trials."""
    return in_kernel() and not headless()


def pick(normal: T, quick: T) -> T:
    """``normal`` when run by a person, ``quick`` under test (e.g. a shorter sweep)."""
    return quick if headless() else normal


def speed(normal: float = 1.0) -> float:
    """Wall-clock pacing for live views: ``normal`` in a live notebook, 0 (as fast as possible) otherwise."""
    return normal if running_as_notebook() else 0.0


def live_viewer(robots: Sequence[tuple[str, Any]], *, height_px: int = 420, **kwargs: Any) -> Any:
    """A :class:`spacebot.viz.live.LiveViewer` shown in the notebook, or None when not live.

    Not live (under test, or outside a kernel), or when the viewer cannot start (one warning),
    this returns None; pass ``viewer.observer(name) if viewer else None`` to ``run_trial``.
    """
    if not running_as_notebook():
        return None
    from spacebot.viz.live import open_live_viewer

    kwargs.setdefault("speed", speed())
    viewer = open_live_viewer(robots, **kwargs)
    if viewer is not None:
        show_url(viewer.url, height_px=height_px)
    return viewer


def show_url(url: str, *, height_px: int = 420) -> None:
    """Display a web page (the MeshCat viewer) in an iframe in the notebook's output."""
    from IPython.display import HTML, display

    display(
        HTML(
            f'<div style="height: {height_px}px; width: 100%; resize: both; overflow: hidden">'
            f'<iframe src="{url}" style="width: 100%; height: 100%; border: none"></iframe></div>'
        )
    )
