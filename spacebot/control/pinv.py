"""The pseudo-inverses the laws use: J_gm⁺ of eq. (12) and (25), Ĥ_fm⁺ of eq. (16).

- :func:`svd`: the thin singular value decomposition they are built on;
- :func:`damped_pinv`: J⁺ by damped least squares, bounded near singularities (:func:`variable_damping`);
- :func:`row_pinv`: the closed form for a full-rank matrix (one row: hᵀ/|h|²);
- :func:`suppression_pinv`: Ĥ_fm⁺ of eq. (16), for one appendage joint or a chain.
"""

from __future__ import annotations

import numpy as np

ROW_PINV_EPS = 1e-12
"""Regularisation of :func:`row_pinv`: |h|² (or the Gram matrix's diagonal) is at least this."""

CHAIN_DAMPING_FRACTION = 1e-2
"""For an appendage of several virtual joints, Ĥ_fm⁺ is damped below σ_min = this × σ_max (see
:func:`suppression_pinv`); one joint, the paper's appendage, is not affected."""


def svd(J: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The thin singular value decomposition J = U diag(σ) Vᵀ, σ descending (``numpy.linalg.svd``).
    LinAlgError if it does not converge."""
    U, sigma, Vt = np.linalg.svd(J, full_matrices=False)
    return U, sigma, Vt


def variable_damping(sigma_min: float, threshold: float, max_damping: float) -> float:
    """λ² of :func:`damped_pinv` (Chiaverini's scheme): 0 for σ_min ≥ ``threshold``, growing smoothly
    below it to ``max_damping²`` at σ_min = 0."""
    if sigma_min < threshold:
        return max_damping**2 * (1.0 - (sigma_min / threshold) ** 2)
    return 0.0


def damped_pinv(J: np.ndarray, threshold: float = 0.02, max_damping: float = 0.02) -> np.ndarray:
    """J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹ that stays bounded near singularities: damped least squares, λ² from the
    smallest singular value σ_min by :func:`variable_damping`.

    The exact pseudo-inverse away from singularities (σ_min ≥ ``threshold``), never larger than
    1/(2λ) near them.
    """
    m, n = J.shape
    if m == 0:
        return np.zeros((n, 0))
    U, sigma, Vt = svd(J)
    lam2 = variable_damping(float(sigma[-1]) if m <= n else 0.0, threshold, max_damping)
    return (Vt.T * (sigma / (sigma**2 + lam2))) @ U.T  # Jᵀ(JJᵀ + λ²I)⁻¹ = V diag(σ / (σ² + λ²)) Uᵀ


def row_pinv(h: np.ndarray, eps: float = ROW_PINV_EPS) -> np.ndarray:
    """Pseudo-inverse of a full-rank matrix in closed form: hᵀ(h hᵀ)⁻¹ when wide (a row: hᵀ/|h|²),
    (hᵀh)⁻¹hᵀ when tall (more appendage joints than arm joints); ``eps`` keeps a zero h finite."""
    if h.shape[0] == 1:
        return h.T / max(float(h[0] @ h[0]), eps)
    if h.shape[0] <= h.shape[1]:
        return h.T @ np.linalg.inv(h @ h.T + eps * np.eye(h.shape[0]))
    return np.linalg.inv(h.T @ h + eps * np.eye(h.shape[1])) @ h.T


def suppression_pinv(H_hat_fm: np.ndarray) -> np.ndarray:
    """Ĥ_fm⁺ of eq. (16): hᵀ/|h|² for one appendage joint; damped least squares for a chain.

    A chain's joints load the arm in nearly parallel directions, so Ĥ_fm is close to rank-deficient
    and the plain pseudo-inverse would command unbounded rates on the weak direction;
    :func:`damped_pinv` with threshold and damping ``CHAIN_DAMPING_FRACTION × σ_max`` bounds that gain.
    """
    if H_hat_fm.shape[0] == 1:
        return row_pinv(H_hat_fm)
    scale = CHAIN_DAMPING_FRACTION * float(np.linalg.norm(H_hat_fm, 2))
    return damped_pinv(H_hat_fm, scale, scale)
