"""Array helpers of the metrics: a signal as rows of samples, and norms over them."""

from __future__ import annotations

import math

import numpy as np


def as_2d(a: np.ndarray) -> np.ndarray:
    """``a`` as a float array of one row per sample: a 1-D signal becomes one column, more dimensions are flattened."""
    a = np.asarray(a, dtype=float)
    if a.ndim == 1:
        return a[:, None]
    return a if a.ndim == 2 else a.reshape(a.shape[0], int(np.prod(a.shape[1:])))


def rms_norm(a: np.ndarray) -> float:
    """RMS over the rows of the row-wise Euclidean norm: sqrt(mean_k |a_k|²); NaN if empty."""
    a = as_2d(a)
    if a.shape[0] == 0:
        return math.nan
    return float(np.sqrt(np.mean(np.sum(a**2, axis=1))))


def max_norm(a: np.ndarray) -> float:
    """Max over the rows of the row-wise Euclidean norm; NaN if empty."""
    a = as_2d(a)
    if a.shape[0] == 0:
        return math.nan
    return float(np.max(np.linalg.norm(a, axis=1)))
