"""Cubic Hermite road curves: the one arithmetic every road evaluator uses.

A :class:`~halfcar_env.road.profile.Road` is a piecewise cubic Hermite curve through
its nodes (heights and exact slopes). :func:`hermite_kernel` evaluates it at any
distances (a Road's ``evaluate`` and its time sampling, eq. (20));
kernels/roads.py, which writes the vector env's batched lane tables, inlines
:func:`hermite_factors` and :func:`hermite_value` instead, forming a sample's factors
once for 16 roads. One copy of the arithmetic, so every path gives the same bits.
"""

from __future__ import annotations

import numba as nb

from ..util.numba_cache import cached_njit

__all__ = ["hermite_factors", "hermite_kernel", "hermite_value"]


@nb.njit(inline="always")
def hermite_factors(t, h):  # pragma: no cover - compiled
    """Factors of the cubic Hermite piece at position t in [0, 1] of an interval of length h:
    y = a0 y0 + a1 m0 + a2 y1 + a3 m1 (the basis h00, h10 h, h01, h11 h) and its
    x-derivative s = d0 (y0 - y1) / h + d1 m0 + d3 m1; returned as (a0, a1, a2, a3, d0,
    d1, d3, h). Every road evaluator forms them here (a Road, the vector env's batched
    tables in kernels/roads.py, which forms them once per sample for 16 roads), so all
    give the same bits."""
    t2 = t * t
    t3 = t2 * t
    return (2.0 * t3 - 3.0 * t2 + 1.0, (t3 - 2.0 * t2 + t) * h, 3.0 * t2 - 2.0 * t3, (t3 - t2) * h,
            6.0 * t2 - 6.0 * t, 3.0 * t2 - 4.0 * t + 1.0, 3.0 * t2 - 2.0 * t, h)  # fmt: skip


@nb.njit(inline="always")
def hermite_value(y0, y1, m0, m1, c8):  # pragma: no cover - compiled
    """(height, slope) of the cubic Hermite piece through (y0, m0), (y1, m1) with the
    factors c8 of :func:`hermite_factors`, term by term in this order (its rounding)."""
    a0, a1, a2, a3, d0, d1, d3, h = c8
    y = a0 * y0 + a1 * m0
    y += a2 * y1 + a3 * m1
    s = d0 * (y0 - y1) / h + d1 * m0
    s += d3 * m1
    return y, s


@cached_njit()
def hermite_kernel(xn, yn, sn, x, scale, y_out, s_out):  # pragma: no cover - compiled
    """Cubic Hermite height and ``scale`` * slope at every x (the one evaluator of a Road).

    A moving node index serves slowly increasing x (time sampling) in O(n); a step
    back or a jump of more than 8 nodes restarts with a binary search. Pinning t to [0, 1] makes x < 0 return y_0
    and x > L return y_L exactly, with zero slope there (flat lead-in / run-out).
    """
    m = xn.shape[0]
    i = 0
    for k in range(x.shape[0]):
        xk = x[k]
        if k == 0 or xk < x[k - 1] or (i + 8 < m and xn[i + 8] <= xk):  # bisect: last node <= xk
            lo, hi = 0, m - 1
            while lo < hi:
                mid = (lo + hi + 1) // 2
                if xn[mid] <= xk:
                    lo = mid
                else:
                    hi = mid - 1
            i = lo
        while i + 1 < m and xn[i + 1] <= xk:
            i += 1
        j = min(i, m - 2)
        h = xn[j + 1] - xn[j]
        t = min(max((xk - xn[j]) / h, 0.0), 1.0)
        y, s = hermite_value(yn[j], yn[j + 1], sn[j], sn[j + 1], hermite_factors(t, h))
        if xk < 0.0 or xk > xn[m - 1]:
            s = 0.0
        y_out[k] = y
        s_out[k] = scale * s
