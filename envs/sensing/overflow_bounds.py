"""Bounds on a stable closed loop's impulse response, for the filters' overflow arguments.

``Σ_j |F^j|`` (elementwise) and ``sup_j ‖F^j‖∞`` of the integer filter's closed-loop matrix
``F``, with a rigorous geometric tail: :func:`closed_loop_sums` one power per product (the
paper's two-state filter), :func:`blocked_closed_loop_sums` a block of powers per product
(the bias filter's slow mode needs ~10⁵ powers).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["BOUND_MARGIN", "blocked_closed_loop_sums", "closed_loop_sums"]

# Margin for the float64 evaluation of the bounds and of the paper form's float products (both
# filters multiply their bounds by it).
BOUND_MARGIN = 1.0 + 1e-9


_SUMS_CACHE: dict[tuple[bytes, float], tuple[NDArray[np.float64], float]] = {}


def closed_loop_sums(
    F: NDArray[np.float64], tail_ratio: float = 1e-9, max_terms: int = 10_000_000
) -> tuple[NDArray[np.float64], float]:
    """Upper bounds on ``Σ_j |F^j|`` (elementwise) and on ``sup_j ‖F^j‖∞``.

    Sums the first J powers exactly; once ``ρ_J = ‖F^J‖∞ < tail_ratio`` the rest obeys
    ``Σ_{j≥J} ‖F^j‖ ≤ ρ_J/(1−ρ_J) · Σ_{j<J} ‖F^j‖`` (sub-multiplicativity), added to every
    element. Raises ``ValueError`` if F is not (numerically) stable.
    """
    key = (np.ascontiguousarray(F, dtype=np.float64).tobytes(), float(tail_ratio))
    if key not in _SUMS_CACHE:  # filters are built often with the same gain
        _SUMS_CACHE[key] = _closed_loop_sums(F, tail_ratio, max_terms)
    total, sup = _SUMS_CACHE[key]
    return total.copy(), sup


def _closed_loop_sums(
    F: NDArray[np.float64], tail_ratio: float, max_terms: int
) -> tuple[NDArray[np.float64], float]:
    n = F.shape[0]
    power = np.eye(n)
    total = np.zeros((n, n))
    norm_sum = 0.0
    sup = 0.0
    for _ in range(max_terms):
        total += np.abs(power)
        nrm = float(np.max(np.sum(np.abs(power), axis=1)))
        norm_sum += nrm
        sup = max(sup, nrm)
        power = power @ F
        rho = float(np.max(np.sum(np.abs(power), axis=1)))
        if rho < tail_ratio:
            return total + norm_sum * rho / (1.0 - rho), sup
    raise ValueError(f"closed-loop matrix F={F.tolist()} is not stable: K does not converge")


_BLOCKED_SUMS_CACHE: dict[bytes, tuple[NDArray[np.float64], float]] = {}


def blocked_closed_loop_sums(
    F: NDArray[np.float64], tail_ratio: float = 1e-9, block: int = 256, max_blocks: int = 100_000
) -> tuple[NDArray[np.float64], float]:
    """Upper bounds on ``Σ_j |F^j|`` (elementwise) and ``sup_j ‖F^j‖∞``, ``block`` powers per
    matrix product.

    The same bound as :func:`closed_loop_sums` (every power summed exactly until
    ``ρ_J = ‖F^J‖∞ < tail_ratio``, then the geometric tail ``ρ_J/(1−ρ_J)·Σ_{j<J} ‖F^j‖``), with
    J a multiple of ``block``: the bias state's slow mode needs ~10⁵ powers, which one product
    at a time takes seconds."""
    key = np.ascontiguousarray(F, dtype=np.float64).tobytes() + repr((tail_ratio, block)).encode()
    if key not in _BLOCKED_SUMS_CACHE:
        n = F.shape[0]
        powers = np.empty((block, n, n))
        powers[0] = np.eye(n)
        for j in range(1, block):
            powers[j] = powers[j - 1] @ F
        step = powers[-1] @ F  # F^block
        head = np.eye(n)  # F^(k·block)
        total = np.zeros((n, n))
        norm_sum = sup = 0.0
        for _ in range(max_blocks):
            chunk = head @ powers  # F^(k·block + j), j < block
            total += np.abs(chunk).sum(axis=0)
            norms = np.abs(chunk).sum(axis=2).max(axis=1)
            norm_sum += float(norms.sum())
            sup = max(sup, float(norms.max()))
            head = head @ step
            rho = float(np.abs(head).sum(axis=1).max())
            if rho < tail_ratio:
                _BLOCKED_SUMS_CACHE[key] = (total + norm_sum * rho / (1.0 - rho), sup)
                break
        else:
            raise ValueError(
                f"closed-loop matrix F={F.tolist()} is not stable: K does not converge"
            )
    total, sup = _BLOCKED_SUMS_CACHE[key]
    return total.copy(), sup
