"""The trial's setup on one BLAS thread.

A trial's setup works on matrices of a few rows (the appendage's e^{L h} of :class:`spacebot.sim.plant.LinearFlow`,
the observer's), yet some of OpenBLAS's routines hand even those to its worker threads (``scipy.linalg.expm``
and ``scipy.linalg.solve`` go through ``getrs``, which threads at any size), and a worker that has been
handed work keeps spinning for a while after it, beside the compiled loop that starts right after the setup
(``spacebot bench`` reports a trial's end-to-end speed against its loop's). On one thread those small routines
give the same numbers (every compare log is unchanged) and leave no worker spinning.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

_controller: Any = None
"""threadpoolctl's view of the BLAS libraries loaded, made at the first use (a few ms: it lists the loaded libraries)."""


@contextlib.contextmanager
def one_blas_thread() -> Iterator[None]:
    """Run the block (or, as a decorator, the function) with every loaded BLAS library on one thread."""
    global _controller
    from threadpoolctl import ThreadpoolController

    if _controller is None:
        import scipy.linalg  # noqa: F401  # scipy's own OpenBLAS is loaded, and so seen

        _controller = ThreadpoolController()
    with _controller.limit(limits=1, user_api="blas"):
        yield


__all__ = ["one_blas_thread"]
