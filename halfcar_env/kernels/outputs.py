"""The control step's named outputs, written for a whole lane block at the end of its interval.

:func:`write_outputs` turns the interval sums of a block (kernels/interval.py) into what
the envs hand out: the reward and its terms, the episode flags and counters, the scalars
of :data:`layout.OUT_NAMES`, the per-lane vectors of :data:`layout.VEC_FIELDS` and the
observation (kernels/sensors.py), each in the dtype the envs hand out, so their Python
converts nothing.

The values are formed as rows of the block first (the ``ROW_STEP`` rows and the interval
sums' own rows: loops over B alone, which vectorise), then copied to the output arrays
one target array per loop. Everything here is inlined into the step kernels and compiles
under their flags (fastmath 'contract').
"""

from __future__ import annotations

import numba as nb

from .actuators import damper_forces
from .layout import (
    ACC_ACC2,
    ACC_EFFORT,
    ACC_HITS,
    ACC_LIFTOFFS,
    ACC_POWER,
    ACC_TIRE_FRONT2,
    ACC_TIRE_REAR2,
    C_DT,
    C_NSUB,
    C_REWARD,
    C_SEMI,
    C_TERM,
    C_VEH,
    COUNT_HITS,
    COUNT_LIFTOFFS,
    FLAG_TERMINATED,
    FLAG_TRUNCATED,
    LANE_K,
    LANE_NLEN,
    LANES,
    OUT_COST,
    OUT_HITS,
    OUT_LIFTOFFS,
    OUT_MEAN_ACC2,
    OUT_MEAN_POWER,
    OUT_MEAN_TIRE_FRONT2,
    OUT_MEAN_TIRE_REAR2,
    OUT_REWARD_TERMS,
    OUT_T,
    REWARD_TERMS,
    ROW_ACC,
    ROW_ACT,
    ROW_DAMP,
    ROW_EPISODE,
    ROW_X,
    STEP_REWARD,
    STEP_TERMS,
    VEC_DAMPING,
    VEC_FORCE,
    VEC_REWARD_VECTOR,
    VEC_STATE,
)
from .newmark import CONTROL_FASTMATH
from .sensors import observe_block

__all__ = ["write_outputs"]


@nb.njit(inline="always", fastmath=CONTROL_FASTMATH)
def _interval_results(B, nv, c):  # pragma: no cover - compiled
    """Interval means in place of the sums, episode counters, reward terms and reward (rows
    of B: a lane loop over B alone, so it vectorises)."""
    W = LANES
    inv = 1.0 / int(c[C_NSUB])
    g_acc, g_f, g_r, g_u = c[C_REWARD], c[C_REWARD + 1], c[C_REWARD + 2], c[C_REWARD + 3]
    A = ROW_ACC * W
    for d in range(nv):
        m_acc2 = B[A + ACC_ACC2 * W + d] * inv
        m_ef2 = B[A + ACC_TIRE_FRONT2 * W + d] * inv
        m_er2 = B[A + ACC_TIRE_REAR2 * W + d] * inv
        m_eff = B[A + ACC_EFFORT * W + d] * inv
        B[A + ACC_ACC2 * W + d] = m_acc2
        B[A + ACC_TIRE_FRONT2 * W + d] = m_ef2
        B[A + ACC_TIRE_REAR2 * W + d] = m_er2
        B[A + ACC_EFFORT * W + d] = m_eff
        B[A + ACC_POWER * W + d] = B[A + ACC_POWER * W + d] * inv
        B[ROW_EPISODE * W + d] = B[ROW_EPISODE * W + d] + B[A + ACC_HITS * W + d]
        B[(ROW_EPISODE + 1) * W + d] = B[(ROW_EPISODE + 1) * W + d] + B[A + ACC_LIFTOFFS * W + d]
        r_acc, r_f, r_r, r_u = -g_acc * m_acc2, -g_f * m_ef2, -g_r * m_er2, -g_u * m_eff
        B[STEP_TERMS * W + d] = r_acc
        B[(STEP_TERMS + 1) * W + d] = r_f
        B[(STEP_TERMS + 2) * W + d] = r_r
        B[(STEP_TERMS + 3) * W + d] = r_u
        B[STEP_REWARD * W + d] = r_acc + r_f + r_r + r_u


@nb.njit(inline="always")
def _copy_row(dst, lo, nv, B, r):  # pragma: no cover - compiled
    """dst[lo:lo + nv] = row r of B (one store target: the loop vectorises)."""
    o = r * LANES
    for d in range(nv):
        dst[lo + d] = B[o + d]


@nb.njit(inline="always", fastmath=CONTROL_FASTMATH)
def _episode_flags(B, lo, nv, c, lanes, flags, out):  # pragma: no cover - compiled
    """Advance the lanes' sample index; their episode flags and time; how many ended."""
    W = LANES
    n_sub = int(c[C_NSUB])
    dt = c[C_DT]
    term = c[C_TERM] > 0.0
    A = ROW_ACC * W
    ended = 0
    for d in range(nv):
        i = lo + d
        k = lanes[i, LANE_K] + n_sub
        lanes[i, LANE_K] = k
        truncated = k + n_sub > lanes[i, LANE_NLEN] - 1
        terminated = term and B[A + ACC_HITS * W + d] + B[A + ACC_LIFTOFFS * W + d] > 0.0
        flags[FLAG_TRUNCATED, i] = truncated
        flags[FLAG_TERMINATED, i] = terminated
        ended += 1 if (truncated or terminated) else 0
        out[OUT_T, i] = k * dt
    return ended


@nb.njit(inline="always", fastmath=CONTROL_FASTMATH)
def _lane_vectors(B, lo, nv, c, vec):  # pragma: no cover - compiled
    """vec[i] of the block's lanes: reward vector, actuator forces, damping, state."""
    W = LANES
    semi = c[C_SEMI] > 0.0
    a, b = c[C_VEH + 7], c[C_VEH + 8]
    A = ROW_ACC * W
    for d in range(nv):
        i = lo + d
        vec[i, VEC_REWARD_VECTOR] = -B[A + ACC_ACC2 * W + d]  # the means (_interval_results)
        vec[i, VEC_REWARD_VECTOR + 1] = -B[A + ACC_TIRE_FRONT2 * W + d]
        vec[i, VEC_REWARD_VECTOR + 2] = -B[A + ACC_TIRE_REAR2 * W + d]
        if semi:
            cf, cr = B[ROW_ACT * W + d], B[(ROW_ACT + 1) * W + d]
            vec[i, VEC_FORCE], vec[i, VEC_FORCE + 1] = damper_forces(B, d, cf, cr, a, b)
            vec[i, VEC_DAMPING], vec[i, VEC_DAMPING + 1] = cf, cr
        else:
            vec[i, VEC_FORCE], vec[i, VEC_FORCE + 1] = B[ROW_ACT * W + d], B[(ROW_ACT + 1) * W + d]
            vec[i, VEC_DAMPING] = B[(ROW_DAMP + 1) * W + d]  # the passive dampers
            vec[i, VEC_DAMPING + 1] = B[(ROW_DAMP + 2) * W + d]
        for j in range(10):
            vec[i, VEC_STATE + j] = B[(ROW_X + j) * W + d]


@nb.njit(inline="always", fastmath=CONTROL_FASTMATH)
def write_outputs(B, blk, lo, nv, c, shared, own, lanes, vdt, ptab, obs, reward, flags, counts, out,
                   vec):  # pragma: no cover - compiled
    """Interval means, rewards, flags, counters, per-lane vectors and observations of a
    block; returns how many of its lanes ended (truncated or terminated).

    The values are formed as rows of B first (loops over B alone, which vectorise), then
    copied out one target array per loop. As one lane loop storing into all the output
    arrays (any of which, to LLVM, may alias B or another) nothing vectorised and every
    value was reloaded after each store: the outputs took 41 % of a serial step, against
    ~27 % now (each removed in turn, side by side, 1024 lanes), with the same bits.
    """
    W = LANES
    _interval_results(B, nv, c)
    ended = _episode_flags(B, lo, nv, c, lanes, flags, out)
    _copy_row(reward, lo, nv, B, STEP_REWARD)
    for j in range(len(REWARD_TERMS)):
        _copy_row(out[OUT_REWARD_TERMS + j], lo, nv, B, STEP_TERMS + j)
    A = ROW_ACC
    _copy_row(out[OUT_MEAN_ACC2], lo, nv, B, A + ACC_ACC2)
    _copy_row(out[OUT_MEAN_TIRE_FRONT2], lo, nv, B, A + ACC_TIRE_FRONT2)
    _copy_row(out[OUT_MEAN_TIRE_REAR2], lo, nv, B, A + ACC_TIRE_REAR2)
    _copy_row(out[OUT_MEAN_POWER], lo, nv, B, A + ACC_POWER)
    _copy_row(out[OUT_HITS], lo, nv, B, A + ACC_HITS)
    _copy_row(out[OUT_LIFTOFFS], lo, nv, B, A + ACC_LIFTOFFS)
    dt = c[C_DT]
    cost, hits, lifts = out[OUT_COST], counts[COUNT_HITS], counts[COUNT_LIFTOFFS]
    for d in range(nv):
        cost[lo + d] = (B[(A + ACC_HITS) * W + d] + B[(A + ACC_LIFTOFFS) * W + d]) * dt
    for d in range(nv):
        hits[lo + d] = int(B[ROW_EPISODE * W + d])  # whole numbers held as float64 in B
        lifts[lo + d] = int(B[(ROW_EPISODE + 1) * W + d])
    _lane_vectors(B, lo, nv, c, vec)
    observe_block(B, blk, lo, nv, c, shared, own, lanes, vdt, ptab, obs)
    return ended
