"""Compiled actuator models of the control driver: commands, delay, lag, semi-active dampers.

* **active**: forces ``u_f, u_r`` [N] between body and wheels; a positive force
  extends the suspension and enters eq. (9) as ``u e_front`` / ``u e_rear``
  (model.py).
* **semi-active**: the front/rear damper coefficients ``c_f, c_r`` [N s/m] replace
  the passive dampers, clipped to ``[c_min, c_max]`` (a linear damper with c >= 0
  only dissipates). Changing C changes ``K_hat = K + a1 C + a0 M``; since only two
  rank-one terms change,
  ``K_hat(c) = K_hat0 + a1 (dc_f e_f e_f^T + dc_r e_r e_r^T)`` and its inverse is a
  rank-2 Woodbury update of the passive ``K_hat0^-1`` (exact, ~100 flops, branch
  free; tested against ``numpy.linalg.inv``).
* **lag**: a first-order lag ``F_{k+1} = F_cmd + (F_k - F_cmd) exp(-dt/lag)`` on the
  force (or damping) models the actuator bandwidth; ``eta = exp(-dt/lag)`` is 0 for
  no lag, so the applied value is then exactly the command.
* **delay** [control steps]: the command applied is the action of that many steps
  earlier, from a per-lane ring buffer; before it arrives the actuator holds its
  reset command.
"""

from __future__ import annotations

import numba as nb

from .layout import LANES, ROW_ACT, ROW_C0, ROW_CMD, ROW_DAMP, ROW_K0, ROW_KINV, V_F, V_R, V_S, V_T


@nb.njit(inline="always")
def push_commands(B, lo, nv, actions, queue, slot_w, slot_r, semi, fmax, cmin, cmax):  # pragma: no cover
    """Clip actions to [-1, 1], map them to forces or dampings, push them through the delay line.

    The command of this interval (``slot_r``: written ``delay`` steps ago) goes to
    the block's command rows.
    """
    W = LANES
    for d in range(nv):
        i = lo + d
        for j in range(2):
            u = min(max(actions[i, j], -1.0), 1.0)
            if semi:
                queue[i, slot_w, j] = cmin + 0.5 * (u + 1.0) * (cmax - cmin)
            else:
                queue[i, slot_w, j] = u * fmax
            B[(ROW_CMD + j) * W + d] = queue[i, slot_r, j]


@nb.njit(inline="always")
def lag_step(B, d, eta):  # pragma: no cover - compiled
    """Advance lane d's applied front/rear values one substep towards the command."""
    W = LANES
    f = B[ROW_CMD * W + d] + (B[ROW_ACT * W + d] - B[ROW_CMD * W + d]) * eta
    r = B[(ROW_CMD + 1) * W + d] + (B[(ROW_ACT + 1) * W + d] - B[(ROW_CMD + 1) * W + d]) * eta
    B[ROW_ACT * W + d] = f
    B[(ROW_ACT + 1) * W + d] = r
    return f, r


@nb.njit(inline="always")
def damper_forces(B, d, cf, cr, a, b):  # pragma: no cover - compiled
    """Forces -c * (extension rate) of front/rear dampers c_f, c_r (the "actuator force")."""
    W = LANES
    u_f = -cf * (B[V_S * W + d] - a * B[V_T * W + d] - B[V_F * W + d])
    u_r = -cr * (B[V_S * W + d] + b * B[V_T * W + d] - B[V_R * W + d])
    return u_f, u_r


@nb.njit(inline="always")
def woodbury(B, d, a, b, a1):  # pragma: no cover - compiled
    """K_hat^-1 of lane d for its current c_f, c_r: rank-2 update of the passive one.

    K_hat(c) = K_hat0 + U D U^T, U = [e_f, e_r], D = a1 diag(c_f - c0_f, c_r - c0_r);
    K_hat^-1 = K0^-1 - Y Z Y^T with Y = K0^-1 U, G = U^T Y and Z = (I + D G)^-1 D
    (symmetric 2x2). det(I + D G) = det K_hat / det K_hat0 > 0 for c >= 0.
    """
    W = LANES
    K = ROW_K0 * W + d
    k00, k01, k02, k03, k04 = B[K], B[K + W], B[K + 2 * W], B[K + 3 * W], B[K + 4 * W]
    k11, k12, k13, k14 = B[K + 5 * W], B[K + 6 * W], B[K + 7 * W], B[K + 8 * W]
    k22, k23, k24 = B[K + 9 * W], B[K + 10 * W], B[K + 11 * W]
    k33, k34, k44 = B[K + 12 * W], B[K + 13 * W], B[K + 14 * W]
    df = a1 * (B[(ROW_DAMP + 1) * W + d] - B[ROW_C0 * W + d])
    dr = a1 * (B[(ROW_DAMP + 2) * W + d] - B[(ROW_C0 + 1) * W + d])
    # Y = K0^-1 e_f, K0^-1 e_r with e_f = [0, 1, -a, -1, 0], e_r = [0, 1, b, 0, -1]
    f0 = k01 - a * k02 - k03
    f1 = k11 - a * k12 - k13
    f2 = k12 - a * k22 - k23
    f3 = k13 - a * k23 - k33
    f4 = k14 - a * k24 - k34
    r0 = k01 + b * k02 - k04
    r1 = k11 + b * k12 - k14
    r2 = k12 + b * k22 - k24
    r3 = k13 + b * k23 - k34
    r4 = k14 + b * k24 - k44
    g_ff = f1 - a * f2 - f3
    g_fr = r1 - a * r2 - r3
    g_rr = r1 + b * r2 - r4
    det = (1.0 + df * g_ff) * (1.0 + dr * g_rr) - df * dr * g_fr * g_fr
    inv = 1.0 / det
    z_ff = df * (1.0 + dr * g_rr) * inv
    z_fr = -df * dr * g_fr * inv
    z_rr = dr * (1.0 + df * g_ff) * inv
    # (Y Z)_i = [f_i z_ff + r_i z_fr, f_i z_fr + r_i z_rr]; K_ij -= (Y Z)_i . Y_j
    p0, q0 = f0 * z_ff + r0 * z_fr, f0 * z_fr + r0 * z_rr
    p1, q1 = f1 * z_ff + r1 * z_fr, f1 * z_fr + r1 * z_rr
    p2, q2 = f2 * z_ff + r2 * z_fr, f2 * z_fr + r2 * z_rr
    p3, q3 = f3 * z_ff + r3 * z_fr, f3 * z_fr + r3 * z_rr
    p4, q4 = f4 * z_ff + r4 * z_fr, f4 * z_fr + r4 * z_rr
    O = ROW_KINV * W + d
    B[O] = k00 - (p0 * f0 + q0 * r0)
    B[O + W] = k01 - (p0 * f1 + q0 * r1)
    B[O + 2 * W] = k02 - (p0 * f2 + q0 * r2)
    B[O + 3 * W] = k03 - (p0 * f3 + q0 * r3)
    B[O + 4 * W] = k04 - (p0 * f4 + q0 * r4)
    B[O + 5 * W] = k11 - (p1 * f1 + q1 * r1)
    B[O + 6 * W] = k12 - (p1 * f2 + q1 * r2)
    B[O + 7 * W] = k13 - (p1 * f3 + q1 * r3)
    B[O + 8 * W] = k14 - (p1 * f4 + q1 * r4)
    B[O + 9 * W] = k22 - (p2 * f2 + q2 * r2)
    B[O + 10 * W] = k23 - (p2 * f3 + q2 * r3)
    B[O + 11 * W] = k24 - (p2 * f4 + q2 * r4)
    B[O + 12 * W] = k33 - (p3 * f3 + q3 * r3)
    B[O + 13 * W] = k34 - (p3 * f4 + q3 * r4)
    B[O + 14 * W] = k44 - (p4 * f4 + q4 * r4)
