"""Small array kernels for the hot loops.

NumPy reduces a short last axis slowly (``x.max(axis=-1)`` on a (1000, 4) array costs several
times a full pass over it), so for the few actions or outcomes of a tabular problem the
reductions below loop over the columns instead: a handful of vectorized operations on whole
columns. Results are identical to the NumPy reductions.
"""

from __future__ import annotations

import numpy as np

__all__ = ["bicgstab", "outcome_columns", "row_expect", "row_max"]

_COLUMN_LOOP_MAX = 16


def row_max(x: np.ndarray) -> np.ndarray:
    """``x.max(axis=-1)`` for ``x`` of shape (..., A)."""
    if x.ndim < 2 or x.shape[-1] > _COLUMN_LOOP_MAX or x.shape[-1] == 0:
        return x.max(axis=-1)
    if x.shape[-1] == 1:
        return x[..., 0].copy()
    m = np.maximum(x[..., 0], x[..., 1])
    for k in range(2, x.shape[-1]):
        np.maximum(m, x[..., k], out=m)
    return m


def outcome_columns(prob: np.ndarray, next_state: np.ndarray) -> tuple[tuple[np.ndarray, ...], ...] | None:
    """The outcome table ``(..., K)`` as ``K`` contiguous ``(prob_k, next_k)`` column pairs.

    ``None`` when ``K`` is too wide for a column loop (then :func:`row_expect` sums the last axis).
    Dropping columns that are zero everywhere (padding) changes no sum.
    """
    K = prob.shape[-1]
    if K > _COLUMN_LOOP_MAX:
        return None
    keep = [k for k in range(K) if k == 0 or np.any(prob[..., k] != 0)]
    return tuple((np.ascontiguousarray(prob[..., k]), np.ascontiguousarray(next_state[..., k])) for k in keep)


def row_expect(
    columns: tuple[tuple[np.ndarray, ...], ...] | None,
    prob: np.ndarray,
    next_state: np.ndarray,
    V: np.ndarray,
) -> np.ndarray:
    """``sum_k prob[..., k] V[..., next_state[..., k]]``, the expectation of ``V`` over the outcomes.

    ``V`` has shape (S,) or (..., S) (a batch of value functions); ``columns`` is
    :func:`outcome_columns` of the same table. A loop over the few outcome columns, each a
    ``np.take`` and a multiply-add over whole arrays, instead of NumPy's slow short-axis sum.
    """
    if columns is None:
        return (prob * V[..., next_state]).sum(axis=-1)
    (p0, n0), *rest = columns
    out = p0 * np.take(V, n0, axis=-1)
    for p, n in rest:
        out += p * np.take(V, n, axis=-1)
    return out


def _dot(a: np.ndarray, b: np.ndarray) -> float:
    # einsum's own loop: a BLAS dot's thread pool stalls badly on a loaded 2-core machine.
    return float(np.einsum("i,i->", a, b))


def bicgstab(L, b, x, r, scale, tol, max_iter):
    """BiCGSTAB (van der Vorst 1992) for ``L x = b`` from ``x`` with residual ``r = b - L x``.

    Stops when ``max |scale r| <= tol`` or after ``max_iter`` iterations; returns
    ``(x, r, iterations)``. Returns early (without converging) on a breakdown: the caller
    restarts from the true residual, which also guards against drift of the recursive one.
    """
    r_hat = r.copy()
    rho = alpha = omega = 1.0
    v = np.zeros_like(x)
    p = np.zeros_like(x)
    for i in range(1, max_iter + 1):
        rho_new = _dot(r_hat, r)
        if rho_new == 0.0 or omega == 0.0:
            return x, r, i
        beta = (rho_new / rho) * (alpha / omega)
        rho = rho_new
        p = r + beta * (p - omega * v)
        v = L(p)
        denom = _dot(r_hat, v)
        if denom == 0.0:
            return x, r, i
        alpha = rho / denom
        s = r - alpha * v
        if np.max(np.abs(scale * s)) <= tol:
            return x + alpha * p, s, i
        t = L(s)
        tt = _dot(t, t)
        omega = _dot(t, s) / tt if tt > 0 else 0.0
        x = x + alpha * p + omega * s
        r = s - omega * t
        if np.max(np.abs(scale * r)) <= tol:
            return x, r, i
    return x, r, max_iter
