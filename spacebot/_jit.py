"""numba's ``njit`` for the loop's small algebra: the same Python code, compiled on first call.

The Python engine's equations stay readable Python; the functions that run every step on small
matrices (a few µs of numpy dispatch each when interpreted) are compiled with :func:`jit`. Compiled
code is cached next to the sources (``__pycache__``), so the compilation cost (a few seconds) is
paid once per installation, not once per run.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np

F = TypeVar("F", bound=Callable[..., Any])


def jit(f: F) -> F:
    """``numba.njit(cache=True)``: nopython mode, compiled code cached on disk."""
    return cast(F, numba.njit(cache=True)(f))


@jit
def bounded(x: np.ndarray, limit: float) -> np.ndarray:
    """x clipped to [−limit, limit] elementwise (a copy); NaN passes through (np.clip's values)."""
    out = np.empty(len(x))
    for i in range(len(x)):
        out[i] = min(max(x[i], -limit), limit) if x[i] == x[i] else x[i]
    return out
