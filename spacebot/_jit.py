"""numba's ``njit`` for the loop's small algebra: the same Python code, compiled on first call.

The Python engine's equations stay readable Python; the functions that run every step on small
matrices (a few µs of numpy dispatch each when interpreted) are compiled with :func:`jit`. Compiled
code is cached next to the sources (``__pycache__``), so the compilation cost (a few seconds) is
paid once per installation, not once per run; the first compilation in a process says so on stderr.

Calling a kernel from Python costs about 50 ns per argument, and boxing an array the kernel
allocated costs more than numpy's own allocation (~0.6 µs inside the loop). So the loop's kernels
take their constants grouped where that reads well, and fill arrays their callers pass in.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np
from numba.core import event

F = TypeVar("F", bound=Callable[..., Any])


class _CompileNotice(event.Listener):
    """Says once, when numba starts compiling one of spacebot's functions (a cache miss), what the wait is."""

    def __init__(self) -> None:
        self.said = False

    def on_start(self, ev: event.Event) -> None:
        dispatcher = (ev.data or {}).get("dispatcher")
        module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
        if not self.said and module.startswith("spacebot"):
            self.said = True
            print(
                "spacebot: numba is compiling the loop's small algebra (once per installation, 10-30 s) ...",
                file=sys.stderr,
                flush=True,
            )

    def on_end(self, ev: event.Event) -> None:
        pass


event.register("numba:compile", _CompileNotice())


def jit(f: F) -> F:
    """``numba.njit(cache=True)``: nopython mode, compiled code cached on disk."""
    return cast(F, numba.njit(cache=True)(f))


@jit
def clipped(x: float, limit: float) -> float:
    """x clipped to [−limit, limit]; NaN passes through (np.clip's value)."""
    return min(max(x, -limit), limit) if x == x else x


@jit
def bound(x: np.ndarray, limit: float) -> None:
    """x clipped to [−limit, limit] elementwise, in place (:func:`clipped`)."""
    for i in range(len(x)):
        x[i] = clipped(x[i], limit)


@jit
def matmul(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A B for the loop's small matrices (any memory layout): plain loops, where a BLAS call's set-up
    costs more than the arithmetic of a 2 × 3 or 6 × 6 product."""
    n, k = A.shape
    m = B.shape[1]
    if B.shape[0] != k:
        raise ValueError("matmul: the inner dimensions differ")
    C = np.zeros((n, m))
    for i in range(n):
        for j in range(k):
            a = A[i, j]
            for l in range(m):
                C[i, l] += a * B[j, l]
    return C


@jit
def matvec(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """A x for a small matrix (any memory layout), as :func:`matmul`."""
    n, k = A.shape
    if x.shape[0] != k:
        raise ValueError("matvec: the matrix's columns and the vector's length differ")
    y = np.zeros(n)
    for i in range(n):
        t = 0.0
        for j in range(k):
            t += A[i, j] * x[j]
        y[i] = t
    return y
