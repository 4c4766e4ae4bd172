"""The control-interval step: N half cars, each on its own road, under actuator commands.

Physics side of the Gymnasium environment (no gymnasium import), in the style of
Gymnasium's ``envs/phys2d/cartpole.py``: compiled pure functions over explicit
arrays. :class:`halfcar_env.kernels.backend.LaneBatch` owns those arrays, so the
single env and the native vector env share one code path (and so step for step the
same numbers).

One *control step* advances every lane by ``n_sub`` Newmark substeps of ``dt``
through :func:`halfcar_env.kernels.newmark._lane_step`, the one Newmark update of the
package (no second copy of the dynamics), holding the commanded action. Per substep:
gather the road inputs, actuate (kernels/actuators.py: lag, semi-active Woodbury
update), integrate, accumulate. Per interval the driver accumulates the means of
seat acceleration^2 and front/rear tire deflection^2 (the signals of eqs. 22-24),
actuator power and effort, and counts suspension-travel-limit hits and tire
lift-offs (static + dynamic tire force < 0); then kernels/outputs.py writes the reward,
the episode flags and counters, the other named outputs of :mod:`halfcar_env.kernels.layout`
and the observation (kernels/sensors.py) in the same compiled call, each in the dtype the
envs hand out, and returns how many lanes ended: the envs' Python reads no row of it
to learn whether anything ended, and converts nothing (measured: ~10 us a step at
1024 lanes, where every such read misses the caches the kernel has just swept).

Road inputs come from float32 tables (see backend.py for the storage and its memory).

The block loop is a ``prange`` (both cores for large N); small N uses a serial
build of the same code, because waking the thread pool costs more than a few blocks
of work, and larger N picks whichever build has been faster lately
(``backend.BuildChooser``).

Determinism. The block function allows FMA contraction but no reassociation
(fastmath={'contract'}): a lane then gets the same bits whether LLVM vectorises its
loop or runs the scalar remainder, so the serial and parallel builds, a single env
and lane i of a vector env all agree bit for bit (tested). 'contract' alone is
~15 % faster per substep than strict IEEE; full fast-math ('reassoc') gained
nothing measurable on top and let each build reorder differently (measured: 1e-9
drifts between builds within 100 steps).
"""

from __future__ import annotations

import math

import numba as nb

from ..util.numba_cache import cached_njit
from .actuators import damper_forces, lag_step, push_commands, woodbury
from .layout import (
    A_C,
    ACC_ACC2,
    ACC_EFFORT,
    ACC_HITS,
    ACC_LIFTOFFS,
    ACC_POWER,
    ACC_TIRE_FRONT2,
    ACC_TIRE_REAR2,
    C_CMAX,
    C_CMIN,
    C_ETA,
    C_FMAX,
    C_KTF,
    C_KTR,
    C_LIMIT,
    C_LOAD_F,
    C_LOAD_R,
    C_NL,
    C_NM,
    C_NSUB,
    C_PER_LANE,
    C_SEMI,
    C_VEH,
    LANE_K,
    LANE_NLEN,
    LANE_ROAD,
    LANES,
    N_ACC,
    N_KINV,
    N_NL,
    N_PHYS,
    N_STATE,
    N_VEH,
    NL_ON,
    PHYS_KT,
    PHYS_NL,
    ROW_ACC,
    ROW_ACT,
    ROW_C0,
    ROW_CMD,
    ROW_DAMP,
    ROW_EPISODE,
    ROW_K0,
    ROW_KINV,
    ROW_PHYS,
    ROW_ROAD,
    ROW_X,
    V_F,
    V_R,
    V_S,
    V_T,
    X_F,
    X_R,
    X_S,
    X_T,
)
from .newmark import (
    CONTROL_FASTMATH,
    _lane_step,
    _lane_step_nl,
)
from .outputs import write_outputs
from .sensors import observe

__all__ = ["gather_states", "interval_parallel", "interval_serial", "reset_lanes", "set_coefficients", "set_physics"]

# The kernels unpack the vehicle constants and the nonlinear elements as 10-tuples.
assert N_VEH == 10 and N_NL == 10, "layout changed: update _tuple10's users"


# ------------------------------------------------------------------ compiled lane parts


@nb.njit(inline="always", fastmath=CONTROL_FASTMATH)
def _accumulate(B, d, veh, kt, u_f, u_r, lim):  # pragma: no cover - compiled
    """Add the post-substep sample of lane d to the interval sums."""
    W = LANES
    a, b = veh[7], veh[8]
    c_tf, c_tr = veh[5], veh[6]
    k_tf, k_tr, load_f, load_r = kt
    x_s, x_t, x_f, x_r = B[X_S * W + d], B[X_T * W + d], B[X_F * W + d], B[X_R * W + d]
    v_s, v_t, v_f, v_r = B[V_S * W + d], B[V_T * W + d], B[V_F * W + d], B[V_R * W + d]
    acc = B[A_C * W + d]
    z_f, zd_f = B[ROW_ROAD * W + d], B[(ROW_ROAD + 1) * W + d]
    z_r, zd_r = B[(ROW_ROAD + 2) * W + d], B[(ROW_ROAD + 3) * W + d]
    e_f = x_f - z_f  # tire deflections: the signals of eqs. (23)-(24)
    e_r = x_r - z_r
    rate_f = v_s - a * v_t - v_f
    rate_r = v_s + b * v_t - v_r
    defl_f = x_s - a * x_t - x_f
    defl_r = x_s + b * x_t - x_r
    tire_f = load_f + k_tf * (z_f - x_f) + c_tf * (zd_f - v_f)  # total tire force
    tire_r = load_r + k_tr * (z_r - x_r) + c_tr * (zd_r - v_r)
    A = ROW_ACC * W + d
    B[A + ACC_ACC2 * W] += acc * acc
    B[A + ACC_TIRE_FRONT2 * W] += e_f * e_f
    B[A + ACC_TIRE_REAR2 * W] += e_r * e_r
    B[A + ACC_POWER * W] += u_f * rate_f + u_r * rate_r
    B[A + ACC_EFFORT * W] += 0.5 * (u_f * u_f + u_r * u_r)
    B[A + ACC_HITS * W] += (1.0 if abs(defl_f) > lim else 0.0) + (1.0 if abs(defl_r) > lim else 0.0)
    B[A + ACC_LIFTOFFS * W] += (1.0 if tire_f < 0.0 else 0.0) + (1.0 if tire_r < 0.0 else 0.0)


@nb.njit(inline="always")
def _in_step(lanes, lo, nv):  # pragma: no cover - compiled
    """(sync, road mode, k, last sample) of a block: sync if its lanes read the same samples.

    A block whose lanes are all on the shared road, or all on their own roads, at the
    same sample (the usual case: episodes in step) reads each substep's inputs as one
    broadcast or one contiguous run of LANES floats per channel.
    """
    mode0, k0, last0 = lanes[lo, LANE_ROAD], lanes[lo, LANE_K], lanes[lo, LANE_NLEN] - 1
    sync = True
    for d in range(1, nv):
        i = lo + d
        if lanes[i, LANE_ROAD] != mode0 or lanes[i, LANE_K] != k0 or lanes[i, LANE_NLEN] - 1 != last0:
            sync = False
    return sync, mode0, k0, last0


@nb.njit(inline="always")
def _gather_road(B, blk, lo, nv, sh, ow, cap, lanes, s, sync, mode0, k0, last0):  # pragma: no cover
    """This substep's road inputs of every lane into the block's road rows.

    Road tables as flat float32 vectors: shared (cap, 4) -> k 4 + j; own (blocks, cap,
    4, W) -> ((blk cap + k) 4 + j) W + d, so the lanes of a block sit side by side.
    The lane loops after this touch B only (no aliasing question, so they vectorise).
    Past the road's end (stepping after truncation) the last sample holds.
    """
    W = LANES
    if sync and mode0 == 0:
        o = min(k0 + 1 + s, last0) * 4
        r0, r1, r2, r3 = sh[o], sh[o + 1], sh[o + 2], sh[o + 3]
        for d in range(nv):
            B[ROW_ROAD * W + d] = r0
            B[(ROW_ROAD + 1) * W + d] = r1
            B[(ROW_ROAD + 2) * W + d] = r2
            B[(ROW_ROAD + 3) * W + d] = r3
    elif sync:
        o = (blk * cap + min(k0 + 1 + s, last0)) * 4 * W
        row = ow[o : o + 4 * W]  # a view: its indices are provably >= 0, so the copy vectorises
        for j in range(4):
            for d in range(nv):
                B[(ROW_ROAD + j) * W + d] = row[j * W + d]
    else:
        for d in range(nv):
            i = lo + d
            kk = min(lanes[i, LANE_K] + 1 + s, lanes[i, LANE_NLEN] - 1)
            if lanes[i, LANE_ROAD] == 0:
                o = kk * 4
                for j in range(4):
                    B[(ROW_ROAD + j) * W + d] = sh[o + j]
            else:
                o = (blk * cap + kk) * 4 * W + d
                for j in range(4):
                    B[(ROW_ROAD + j) * W + d] = ow[o + j * W]


@nb.njit(inline="always", fastmath=CONTROL_FASTMATH)
def _road_forcing(B, d, veh, kt):  # pragma: no cover - compiled
    """Tire forcing k_t z_R + c_t dz_R/dt of lane d, front and rear, eq. (13)."""
    W = LANES
    f = kt[0] * B[ROW_ROAD * W + d] + veh[5] * B[(ROW_ROAD + 1) * W + d]
    r = kt[1] * B[(ROW_ROAD + 2) * W + d] + veh[6] * B[(ROW_ROAD + 3) * W + d]
    return f, r


@nb.njit(inline="always", fastmath=CONTROL_FASTMATH)
def _semi_active_substep(B, d0, d1, s, veh, nm, kt, nl, eta, lim):  # pragma: no cover - compiled
    """One substep of lanes d0:d1 with controlled dampers (the damper forces are u).

    The controlled dampers are the commanded linear coefficients: the damper asymmetry
    of the nonlinear car does not apply to them (its bump stops, progressive springs
    and tire lift-off do).
    """
    W = LANES
    a, b, a1 = veh[7], veh[8], nm[1]
    for d in range(d0, d1):
        cf, cr = lag_step(B, d, eta)
        B[(ROW_DAMP + 1) * W + d] = cf
        B[(ROW_DAMP + 2) * W + d] = cr
    if s == 0 or eta > 0.0:  # the damping changed: new K_hat^-1
        for d in range(d0, d1):
            woodbury(B, d, a, b, a1)
    if nl[NL_ON] > 0.0:
        for d in range(d0, d1):
            F_tf, F_tr = _road_forcing(B, d, veh, kt)
            _lane_step_nl(B, d, veh, nm, nl, 0.0, 0.0, F_tf, F_tr, F_tf, F_tr, 0.0)
            u_f, u_r = damper_forces(B, d, B[(ROW_DAMP + 1) * W + d], B[(ROW_DAMP + 2) * W + d], a, b)
            _accumulate(B, d, veh, kt, u_f, u_r, lim)
    else:
        for d in range(d0, d1):
            F_tf, F_tr = _road_forcing(B, d, veh, kt)
            _lane_step(B, d, veh, nm, 0.0, 0.0, F_tf, F_tr)
            u_f, u_r = damper_forces(B, d, B[(ROW_DAMP + 1) * W + d], B[(ROW_DAMP + 2) * W + d], a, b)
            _accumulate(B, d, veh, kt, u_f, u_r, lim)


@nb.njit(inline="always", fastmath=CONTROL_FASTMATH)
def _active_substep(B, d0, d1, veh, nm, kt, nl, eta, lim):  # pragma: no cover - compiled
    """One substep of lanes d0:d1 with force actuators.

    u_f e_front + u_r e_rear (model.py) plus the road forcing of eq. (13); the
    linear and the nonlinear step are two loops, not a branch per lane, so the
    linear one stays a plain vectorisable loop.
    """
    a, b = veh[7], veh[8]
    if nl[NL_ON] > 0.0:
        for d in range(d0, d1):
            u_f, u_r = lag_step(B, d, eta)
            F_tf, F_tr = _road_forcing(B, d, veh, kt)
            _lane_step_nl(B, d, veh, nm, nl, u_f + u_r, b * u_r - a * u_f, F_tf - u_f, F_tr - u_r, F_tf, F_tr, 1.0)
            _accumulate(B, d, veh, kt, u_f, u_r, lim)
    else:
        for d in range(d0, d1):
            u_f, u_r = lag_step(B, d, eta)
            F_tf, F_tr = _road_forcing(B, d, veh, kt)
            _lane_step(B, d, veh, nm, u_f + u_r, b * u_r - a * u_f, F_tf - u_f, F_tr - u_r)
            _accumulate(B, d, veh, kt, u_f, u_r, lim)


@nb.njit(inline="always")
def _tuple10(x, o, stride):  # pragma: no cover - compiled
    """(x[o], x[o + stride], ..., x[o + 9 stride]) as a tuple (the kernels' constant packs)."""
    return (x[o], x[o + stride], x[o + 2 * stride], x[o + 3 * stride], x[o + 4 * stride], x[o + 5 * stride],
            x[o + 6 * stride], x[o + 7 * stride], x[o + 8 * stride], x[o + 9 * stride])  # fmt: skip


@nb.njit(inline="always")
def _lane_constants(B, d):  # pragma: no cover - compiled
    """(veh, kt, nl) of lane d from its physics rows (ROW_PHYS; layout order)."""
    W = LANES
    o = ROW_PHYS * W + d
    veh = _tuple10(B, o, W)
    k = o + PHYS_KT * W
    kt = (B[k], B[k + W], B[k + 2 * W], B[k + 3 * W])
    return veh, kt, _tuple10(B, o + PHYS_NL * W, W)


@nb.njit(inline="always", fastmath=CONTROL_FASTMATH)
def _substep(B, d0, d1, s, semi, veh, nm, kt, nl, eta, lim):  # pragma: no cover - compiled
    if semi:
        _semi_active_substep(B, d0, d1, s, veh, nm, kt, nl, eta, lim)
    else:
        _active_substep(B, d0, d1, veh, nm, kt, nl, eta, lim)


@nb.njit(inline="always", fastmath=CONTROL_FASTMATH)
def _begin(B, blk, c, lanes, actions, queue, slot_w, slot_r):  # pragma: no cover - compiled
    """Start a block's interval: push the commands, clear the sums; (lanes in the block, semi)."""
    W = LANES
    lo = blk * W
    nv = min(W, lanes.shape[0] - lo)
    semi = c[C_SEMI] > 0.0
    push_commands(B, lo, nv, actions, queue, slot_w, slot_r, semi, c[C_FMAX], c[C_CMIN], c[C_CMAX])
    for r in range(ROW_ACC, ROW_ACC + N_ACC):
        for d in range(nv):
            B[r * W + d] = 0.0
    return nv, semi


@nb.njit(fastmath=CONTROL_FASTMATH)
def _block(B, blk, c, shared, own, lanes, vdt, ptab, actions, queue, slot_w, slot_r, obs, reward, flags, counts, out,
           vec):  # pragma: no cover - compiled
    """One lane block through one control interval (the body of the prange): the lanes
    step together with the constants of ``c``; how many of them ended."""
    nv, semi = _begin(B, blk, c, lanes, actions, queue, slot_w, slot_r)
    veh = _tuple10(c, C_VEH, 1)
    nm = (c[C_NM], c[C_NM + 1], c[C_NM + 2], c[C_NM + 3], c[C_NM + 4], c[C_NM + 5], c[C_NM + 6], c[C_NM + 7])
    kt = (c[C_KTF], c[C_KTR], c[C_LOAD_F], c[C_LOAD_R])
    nl = _tuple10(c, C_NL, 1)
    eta, lim = c[C_ETA], c[C_LIMIT]
    lo = blk * LANES
    sh, ow, cap = shared.reshape(-1), own.reshape(-1), own.shape[1]
    sync, mode0, k0, last0 = _in_step(lanes, lo, nv)
    for s in range(int(c[C_NSUB])):
        _gather_road(B, blk, lo, nv, sh, ow, cap, lanes, s, sync, mode0, k0, last0)
        _substep(B, 0, nv, s, semi, veh, nm, kt, nl, eta, lim)
    return write_outputs(B, blk, lo, nv, c, shared, own, lanes, vdt, ptab, obs, reward, flags, counts, out, vec)


@nb.njit(fastmath=CONTROL_FASTMATH)
def _block_per_lane(B, blk, c, shared, own, lanes, vdt, ptab, actions, queue, slot_w, slot_r, obs, reward, flags,
                    counts, out, vec):  # pragma: no cover - compiled
    """:func:`_block` with per-lane physics (``randomize``): each lane steps with its own
    constants (ROW_PHYS), one lane at a time. A separate function, so the shared-constant
    block above keeps its code (a branch between the two cost it ~5 %)."""
    nv, semi = _begin(B, blk, c, lanes, actions, queue, slot_w, slot_r)
    nm = (c[C_NM], c[C_NM + 1], c[C_NM + 2], c[C_NM + 3], c[C_NM + 4], c[C_NM + 5], c[C_NM + 6], c[C_NM + 7])
    eta, lim = c[C_ETA], c[C_LIMIT]
    lo = blk * LANES
    sh, ow, cap = shared.reshape(-1), own.reshape(-1), own.shape[1]
    sync, mode0, k0, last0 = _in_step(lanes, lo, nv)
    for s in range(int(c[C_NSUB])):
        _gather_road(B, blk, lo, nv, sh, ow, cap, lanes, s, sync, mode0, k0, last0)
        for d in range(nv):
            veh, kt, nl = _lane_constants(B, d)
            _substep(B, d, d + 1, s, semi, veh, nm, kt, nl, eta, lim)
    return write_outputs(B, blk, lo, nv, c, shared, own, lanes, vdt, ptab, obs, reward, flags, counts, out, vec)


@nb.njit(inline="always")
def _first_bad_action(actions):  # pragma: no cover - compiled
    for i in range(actions.shape[0]):
        for j in range(actions.shape[1]):
            if not math.isfinite(actions[i, j]):
                return i
    return -1


@nb.njit(inline="always")
def _slots(actions, queue, head):  # pragma: no cover - compiled
    """(first lane with a non-finite action or -1, delay-line slot to write, slot to read)."""
    depth = queue.shape[1]
    # the read slot holds the command written `delay` steps ago
    return _first_bad_action(actions), head % depth, (head + 1) % depth


@cached_njit(parallel=True, nogil=True)  # nogil: road prefetching (prefetch.py) runs beside it
def interval_parallel(Bs, c, shared, own, lanes, vdt, ptab, actions, queue, head, obs, reward, flags, counts, out,
                      vec):  # pragma: no cover - compiled
    """Every lane block through one control interval (prange over blocks).

    Returns (bad, ended): the first lane with a non-finite action (nothing stepped) or
    -1, and how many lanes ended (truncated or terminated) this interval.
    """
    bad, slot_w, slot_r = _slots(actions, queue, head)
    if bad >= 0:
        return bad, 0
    ended = 0
    if c[C_PER_LANE] > 0.0:
        for blk in nb.prange(Bs.shape[0]):
            ended += _block_per_lane(Bs[blk], blk, c, shared, own, lanes, vdt, ptab, actions, queue, slot_w, slot_r,
                                     obs, reward, flags, counts, out, vec)  # fmt: skip
    else:
        for blk in nb.prange(Bs.shape[0]):
            ended += _block(Bs[blk], blk, c, shared, own, lanes, vdt, ptab, actions, queue, slot_w, slot_r, obs,
                            reward, flags, counts, out, vec)  # fmt: skip
    return -1, ended


@cached_njit(nogil=True)
def interval_serial(Bs, c, shared, own, lanes, vdt, ptab, actions, queue, head, obs, reward, flags, counts, out,
                    vec):  # pragma: no cover - compiled
    """:func:`interval_parallel` on one thread (small batches; the same bits). A separate
    function, not a second build of one: Numba's cache index would not tell the two apart."""
    bad, slot_w, slot_r = _slots(actions, queue, head)
    if bad >= 0:
        return bad, 0
    per_lane = c[C_PER_LANE] > 0.0
    ended = 0
    for blk in range(Bs.shape[0]):
        if per_lane:
            ended += _block_per_lane(Bs[blk], blk, c, shared, own, lanes, vdt, ptab, actions, queue, slot_w, slot_r,
                                     obs, reward, flags, counts, out, vec)  # fmt: skip
        else:
            ended += _block(Bs[blk], blk, c, shared, own, lanes, vdt, ptab, actions, queue, slot_w, slot_r, obs,
                            reward, flags, counts, out, vec)  # fmt: skip
    return -1, ended


@cached_njit()
def reset_lanes(Bs, c, shared, own, lanes, vdt, ptab, queue, idx, S0, cmd0, obs):  # pragma: no cover
    """Put lanes idx at rest (state S0[:, m]) at sample 0 of their road; observe them."""
    W = LANES
    semi = c[C_SEMI] > 0.0
    for m in range(idx.shape[0]):
        i = idx[m]
        blk, d = i // W, i % W
        B = Bs[blk]
        for r in range(N_STATE):
            B[(ROW_X + r) * W + d] = S0[r, m]
        for j in range(2):
            B[(ROW_ACT + j) * W + d] = cmd0[j]
            B[(ROW_CMD + j) * W + d] = cmd0[j]
            # semi-active: the reset damping; active: the passive dampers stay
            B[(ROW_DAMP + 1 + j) * W + d] = cmd0[j] if semi else B[(ROW_C0 + j) * W + d]
            for q in range(queue.shape[1]):
                queue[i, q, j] = cmd0[j]
        if semi:
            woodbury(B, d, c[C_VEH + 7], c[C_VEH + 8], c[C_NM + 1])
        else:
            for r in range(N_KINV):
                B[(ROW_KINV + r) * W + d] = B[(ROW_K0 + r) * W + d]
        mode = lanes[i, LANE_ROAD]
        for j in range(4):
            B[(ROW_ROAD + j) * W + d] = shared[0, j] if mode == 0 else own[blk, 0, j, d]
        for r in range(ROW_ACC, ROW_ACC + N_ACC):
            B[r * W + d] = 0.0
        B[ROW_EPISODE * W + d] = 0.0
        B[(ROW_EPISODE + 1) * W + d] = 0.0
        lanes[i, LANE_K] = 0
        observe(B, blk, d, c, shared, own, mode, 0, lanes[i, LANE_NLEN], vdt[i], ptab, obs, m)


@cached_njit()
def set_coefficients(Bs, idx, coef):  # pragma: no cover - compiled
    """Passive K_hat^-1 and dampers of lanes idx (coef (N_COEF, m), newmark.lane_coefficients)."""
    W = LANES
    for m in range(idx.shape[0]):
        i = idx[m]
        B = Bs[i // W]
        d = i % W
        for r in range(N_KINV):
            B[(ROW_KINV + r) * W + d] = coef[r, m]
            B[(ROW_K0 + r) * W + d] = coef[r, m]
        for r in range(3):
            B[(ROW_DAMP + r) * W + d] = coef[N_KINV + r, m]
        B[ROW_C0 * W + d] = coef[N_KINV + 1, m]
        B[(ROW_C0 + 1) * W + d] = coef[N_KINV + 2, m]


@cached_njit()
def set_physics(Bs, idx, phys):  # pragma: no cover - compiled
    """Physics rows of lanes idx (phys (N_PHYS, m), :func:`lane_physics` per lane)."""
    W = LANES
    for m in range(idx.shape[0]):
        i = idx[m]
        B = Bs[i // W]
        d = i % W
        for r in range(N_PHYS):
            B[(ROW_PHYS + r) * W + d] = phys[r, m]


@cached_njit()
def gather_states(Bs, n_lanes, out):  # pragma: no cover - compiled
    """x, v, a of every lane into out (n, 15)."""
    W = LANES
    for i in range(n_lanes):
        B = Bs[i // W]
        d = i % W
        for r in range(N_STATE):
            out[i, r] = B[(ROW_X + r) * W + d]
