"""The one owner of the compiled kernels' memory layout: lanes, rows, constants, outputs.

Every design or environment is one *lane*. Lanes are grouped in blocks of
:data:`LANES`; a block is one flat float64 buffer of ``rows * LANES`` values, row r
of lane d at ``r * LANES + d``. One buffer with compile-time row offsets lets LLVM
prove that rows do not alias, so the lane loops vectorise (AVX2: four registers of
float64 per row) without run-time alias checks.

Everything here is a plain int (or a tuple of names): Numba freezes module globals
into the compiled code as constants, and :mod:`halfcar_env.util.numba_cache` makes
a change to this file recompile every kernel. Names are the owners; every index is
derived from them, so no position is typed twice.
"""

from __future__ import annotations

from typing import Final

from ..model import N_DOF  # z = [z_c, z_s, theta_s, z_tf, z_tr], eq. (14)

N_STATE: Final[int] = 3 * N_DOF  # x, v, a of the Newmark state

#: Lanes per block (measured best of 8, 16, 32 on AVX2).
LANES: Final[int] = 16

# ------------------------------------------------------------------ Newmark block rows
# Shared by the population driver and the control driver (kernels/newmark.py).
ROW_X: Final[int] = 0  # 5 rows: displacements
ROW_V: Final[int] = ROW_X + N_DOF  # 5 rows: velocities
ROW_A: Final[int] = ROW_V + N_DOF  # 5 rows: accelerations
ROW_KINV: Final[int] = ROW_A + N_DOF  # 15 rows: packed upper triangle of K_hat^-1
N_KINV: Final[int] = N_DOF * (N_DOF + 1) // 2
ROW_DAMP: Final[int] = ROW_KINV + N_KINV  # 3 rows: c_s, c_f, c_r in use
ROW_SUM: Final[int] = ROW_DAMP + 3  # 3 rows: sums of squares of the f1-f3 signals
POPULATION_ROWS: Final[int] = ROW_SUM + 3
# One row per state entry: X_* displacements, V_* velocities, A_* accelerations of the
# seat (C), body heave (S) and pitch (T), front (F) and rear (R) wheel.
X_C, X_S, X_T, X_F, X_R = (ROW_X + i for i in range(N_DOF))
V_C, V_S, V_T, V_F, V_R = (ROW_V + i for i in range(N_DOF))
A_C, A_S, A_T, A_F, A_R = (ROW_A + i for i in range(N_DOF))

#: Rows of the per-lane coefficient array (n_coef, n): packed K_hat^-1, then c_s, c_f, c_r.
N_COEF: Final[int] = N_KINV + 3
#: (i, j) of each packed K_hat^-1 entry, row-major upper triangle.
KINV_PACKING: Final[tuple[tuple[int, int], ...]] = tuple(
    (i, j) for i in range(N_DOF) for j in range(i, N_DOF)
)

# ------------------------------------------------------------------ spectral block rows
# The frequency-response kernel's block (kernels/spectral_kernel.py): the six design
# variables of eq. (19), then the three sums of weight |H|^2 of f1-f3.
ROW_DESIGN: Final[int] = 0  # 6 rows: k_s, c_s, k_f, c_f, k_r, c_r
ROW_SPECTRAL_SUM: Final[int] = ROW_DESIGN + 6
SPECTRAL_ROWS: Final[int] = ROW_SPECTRAL_SUM + 3

# ------------------------------------------------------------------ nonlinear elements
#: The nonlinear elements' constants (a tuple the kernels take; newmark.nonlinear_constants).
NL_NAMES: Final[tuple[str, ...]] = (
    "on", "liftoff", "load_front", "load_rear", "k_tf", "k_tr", "bump_travel", "bump_stiffness",
    "rebound_ratio", "k3",
)  # fmt: skip
NL_ON: Final[int] = NL_NAMES.index("on")
NL_LIFTOFF: Final[int] = NL_NAMES.index("liftoff")
NL_LOAD_F: Final[int] = NL_NAMES.index("load_front")
NL_LOAD_R: Final[int] = NL_NAMES.index("load_rear")
NL_KTF: Final[int] = NL_NAMES.index("k_tf")
NL_KTR: Final[int] = NL_NAMES.index("k_tr")
NL_TRAVEL: Final[int] = NL_NAMES.index("bump_travel")
NL_KBS: Final[int] = NL_NAMES.index("bump_stiffness")
NL_RATIO: Final[int] = NL_NAMES.index("rebound_ratio")
NL_K3: Final[int] = NL_NAMES.index("k3")

# A lane's physics constants, the order of the per-lane rows (ROW_PHYS) and of the
# constant vector's C_VEH / C_KTF.. / C_NL parts.
N_VEH: Final[int] = 10  # newmark.vehicle_constants: m_c m_s I_s m_tf m_tr c_tf c_tr a b r
N_KT: Final[int] = 4  # k_tf, k_tr, static load front, rear
N_NL: Final[int] = len(NL_NAMES)
N_PHYS: Final[int] = N_VEH + N_KT + N_NL  # a lane's physics rows (ROW_PHYS)
PHYS_VEH: Final[int] = 0
PHYS_KT: Final[int] = N_VEH
PHYS_NL: Final[int] = N_VEH + N_KT

# ------------------------------------------------------------------ observations, reward terms
#: Sensor entries of ``observation="sensors"``, in the order the kernel writes them.
SENSOR_NAMES: Final[tuple[str, ...]] = (
    "seat_acc", "body_acc_front", "body_acc_rear", "deflection_front", "deflection_rear",
    "deflection_rate_front", "deflection_rate_rear", "body_velocity_front", "body_velocity_rear",
    "wheel_acc_front", "wheel_acc_rear",
)  # fmt: skip
N_SENSORS: Final[int] = len(SENSOR_NAMES)
#: ``observation="full_state"`` entries before the preview, in kernel order.
FULL_STATE_NAMES: Final[tuple[str, ...]] = (
    "z_c", "z_s", "theta_s", "z_tf", "z_tr", "dz_c", "dz_s", "dtheta_s", "dz_tf", "dz_tr",
    "z_Rf", "dz_Rf", "z_Rr", "dz_Rr",
)  # fmt: skip
N_FULL_STATE: Final[int] = len(FULL_STATE_NAMES)
#: Reward terms, in the order of the reward weights and of the outputs below.
REWARD_TERMS: Final[tuple[str, ...]] = ("seat_acc", "tire_front", "tire_rear", "effort")

# ------------------------------------------------------------------ control block rows
# The control driver's block: the Newmark rows above, then these (kernels/interval.py).
ROW_CMD: Final[int] = POPULATION_ROWS  # 2: delayed command of this interval ([N] or [N s/m])
ROW_ACT: Final[int] = ROW_CMD + 2  # 2: applied force / damping (the lag filter's state)
ROW_K0: Final[int] = ROW_ACT + 2  # 15: passive K_hat^-1, base of the semi-active update
ROW_C0: Final[int] = ROW_K0 + N_KINV  # 2: passive c_f, c_r
ROW_ROAD: Final[int] = ROW_C0 + 2  # 4: current z_Rf, dz_Rf/dt, z_Rr, dz_Rr/dt
ROW_ACC: Final[int] = ROW_ROAD + 4  # interval sums, ACC_NAMES order (the first five become means as the step writes its outputs)
ACC_NAMES: Final[tuple[str, ...]] = ("acc2", "tire_front2", "tire_rear2", "power", "effort", "hits", "liftoffs")
N_ACC: Final[int] = len(ACC_NAMES)
ACC_ACC2: Final[int] = ACC_NAMES.index("acc2")
ACC_TIRE_FRONT2: Final[int] = ACC_NAMES.index("tire_front2")
ACC_TIRE_REAR2: Final[int] = ACC_NAMES.index("tire_rear2")
ACC_POWER: Final[int] = ACC_NAMES.index("power")
ACC_EFFORT: Final[int] = ACC_NAMES.index("effort")
ACC_HITS: Final[int] = ACC_NAMES.index("hits")
ACC_LIFTOFFS: Final[int] = ACC_NAMES.index("liftoffs")
ROW_EPISODE: Final[int] = ROW_ACC + N_ACC  # 2: episode counts (travel-limit hits, lift-offs)
# The step's outputs as rows, before they are copied out of the block (kernels/outputs.py
# writes them in lane loops over B alone, which vectorise, and then copies the rows to the
# output arrays): the sensor observation, the weighted reward terms and the reward.
ROW_STEP: Final[int] = ROW_EPISODE + 2
STEP_OBS: Final[int] = ROW_STEP  # N_SENSORS rows (observation="sensors", SENSOR_NAMES order)
STEP_TERMS: Final[int] = STEP_OBS + N_SENSORS  # len(REWARD_TERMS) rows, in that order
STEP_REWARD: Final[int] = STEP_TERMS + len(REWARD_TERMS)  # 1 row
N_STEP_ROWS: Final[int] = STEP_REWARD + 1 - ROW_STEP
# A lane's own vehicle constants (env option ``randomize``; read only when C_PER_LANE is
# set): the vehicle_constants (N_VEH), then k_tf, k_tr, static loads (N_KT), then NL_NAMES.
ROW_PHYS: Final[int] = ROW_STEP + N_STEP_ROWS
CONTROL_ROWS: Final[int] = ROW_PHYS + N_PHYS

# Columns of a lane's integer bookkeeping row.
LANE_ROAD: Final[int] = 0  # 0: the shared road table, 1: the lane's own
LANE_K: Final[int] = 1  # current sample index k (t = k dt)
LANE_NLEN: Final[int] = 2  # samples of the lane's road
N_LANE_INTS: Final[int] = 3

# ------------------------------------------------------------------ constant vector
# The float64 vector the control kernels read once per call (constants.kernel_constants).
N_NM: Final[int] = 8  # Newmark's a0..a7
CONST_NAMES: Final[tuple[str, ...]] = (
    "k_tf", "k_tr", "load_front", "load_rear", "n_sub", "semi_active", "lag_eta", "max_force",
    "c_min", "c_max", "travel_limit", "full_state", "n_preview", "preview_distance",
    "terminate", "dt", "preview_inv_scale", "per_lane_physics",
)  # fmt: skip
C_VEH: Final[int] = 0
C_NM: Final[int] = C_VEH + N_VEH
_C0: Final[int] = C_NM + N_NM
C_KTF: Final[int] = _C0 + CONST_NAMES.index("k_tf")
C_KTR: Final[int] = _C0 + CONST_NAMES.index("k_tr")
C_LOAD_F: Final[int] = _C0 + CONST_NAMES.index("load_front")
C_LOAD_R: Final[int] = _C0 + CONST_NAMES.index("load_rear")
C_NSUB: Final[int] = _C0 + CONST_NAMES.index("n_sub")
C_SEMI: Final[int] = _C0 + CONST_NAMES.index("semi_active")
C_ETA: Final[int] = _C0 + CONST_NAMES.index("lag_eta")
C_FMAX: Final[int] = _C0 + CONST_NAMES.index("max_force")
C_CMIN: Final[int] = _C0 + CONST_NAMES.index("c_min")
C_CMAX: Final[int] = _C0 + CONST_NAMES.index("c_max")
C_LIMIT: Final[int] = _C0 + CONST_NAMES.index("travel_limit")
C_FULL: Final[int] = _C0 + CONST_NAMES.index("full_state")
C_NPREV: Final[int] = _C0 + CONST_NAMES.index("n_preview")
C_DPREV: Final[int] = _C0 + CONST_NAMES.index("preview_distance")
C_TERM: Final[int] = _C0 + CONST_NAMES.index("terminate")
C_DT: Final[int] = _C0 + CONST_NAMES.index("dt")
C_PREVIEW_INV: Final[int] = _C0 + CONST_NAMES.index("preview_inv_scale")
C_PER_LANE: Final[int] = _C0 + CONST_NAMES.index("per_lane_physics")  # 1.0: read ROW_PHYS per lane
#: 4 entries: reward weight / normaliser^2 of each of REWARD_TERMS.
C_REWARD: Final[int] = _C0 + len(CONST_NAMES)
#: N_SENSORS entries: 1 / scale of each sensor (the observation is value / scale).
C_SENSOR_INV: Final[int] = C_REWARD + len(REWARD_TERMS)
#: N_NL entries: the nonlinear elements (newmark.nonlinear_constants; NL_ON 0: the linear step).
C_NL: Final[int] = C_SENSOR_INV + N_SENSORS
N_CONST: Final[int] = C_NL + N_NL

#: Observations are clipped to +-OBS_BOUND (a finite Box; reached only by a runaway).
OBS_BOUND: Final[float] = 1.0e3

# ------------------------------------------------------------------ outputs of a control step
# A control step writes, per lane i: reward[i] (float64), flags[FLAG_*, i] (bool),
# counts[COUNT_*, i] (int64), out[OUT_*, i] (float64) and vec[i, VEC_*] (float64), each
# in the dtype the env hands out, so the env adapters pass rows on without converting
# them (the vector env's infos are these rows).

#: Rows of the (N_FLAG, n) bool episode flags of a control step (adjacent: one slice gives both).
FLAG_NAMES: Final[tuple[str, ...]] = (
    "truncated",  # fewer than n_sub road samples remain
    "terminated",  # terminate_on_limit and a hit or lift-off this interval
)
N_FLAG: Final[int] = len(FLAG_NAMES)
FLAG_TRUNCATED: Final[int] = FLAG_NAMES.index("truncated")
FLAG_TERMINATED: Final[int] = FLAG_NAMES.index("terminated")

#: Rows of the (N_COUNT, n) int64 episode counters of a control step.
COUNT_NAMES: Final[tuple[str, ...]] = (
    "episode_hits",  # travel-limit hits so far this episode (samples x suspensions)
    "episode_liftoffs",  # tire lift-offs so far this episode (samples x tires)
)
N_COUNT: Final[int] = len(COUNT_NAMES)
COUNT_HITS: Final[int] = COUNT_NAMES.index("episode_hits")
COUNT_LIFTOFFS: Final[int] = COUNT_NAMES.index("episode_liftoffs")

#: Rows of the (N_OUT, n) float64 per-lane scalars of a control step (the reward is its own (n,) array).
OUT_NAMES: Final[tuple[str, ...]] = (
    "reward_seat_acc", "reward_tire_front", "reward_tire_rear", "reward_effort",  # weighted terms
    "mean_acc2",  # [m^2/s^4] interval mean of the seat acceleration^2
    "mean_tire_front2", "mean_tire_rear2",  # [m^2]
    "mean_power",  # [W] mean mechanical power the actuators put into the car
    "hits",  # travel-limit hits in this interval (samples x suspensions)
    "liftoffs",  # tire lift-offs in this interval (samples x tires)
    "cost",  # [s] (hits + liftoffs) dt: time over the travel limit or off the road (Safety-Gymnasium cost)
    "t",  # [s] time at the end of the interval
)  # fmt: skip
N_OUT: Final[int] = len(OUT_NAMES)
#: name -> row of the per-lane scalars.
OUT: Final[dict[str, int]] = {name: i for i, name in enumerate(OUT_NAMES)}
OUT_REWARD_TERMS: Final[int] = OUT_NAMES.index("reward_seat_acc")  # 4 rows, REWARD_TERMS order
OUT_MEAN_ACC2: Final[int] = OUT_NAMES.index("mean_acc2")
OUT_MEAN_TIRE_FRONT2: Final[int] = OUT_NAMES.index("mean_tire_front2")
OUT_MEAN_TIRE_REAR2: Final[int] = OUT_NAMES.index("mean_tire_rear2")
OUT_MEAN_POWER: Final[int] = OUT_NAMES.index("mean_power")
OUT_HITS: Final[int] = OUT_NAMES.index("hits")
OUT_LIFTOFFS: Final[int] = OUT_NAMES.index("liftoffs")
OUT_COST: Final[int] = OUT_NAMES.index("cost")
OUT_T: Final[int] = OUT_NAMES.index("t")

#: Columns of the (n, N_VEC) float64 per-lane vectors of a control step: (name, width).
VEC_FIELDS: Final[tuple[tuple[str, int], ...]] = (
    ("reward_vector", 3),  # -[<acc^2>, <e_f^2>, <e_r^2>] (SI)
    ("force", 2),  # [N] applied actuator / controlled-damper forces, end of interval
    ("damping", 2),  # [N s/m] front/rear damping in use (active: the passive c_f, c_r)
    ("state", 2 * N_DOF),  # z [m, m, rad, m, m], dz/dt
)


def _vec_offsets() -> dict[str, slice]:
    out, start = {}, 0
    for name, width in VEC_FIELDS:
        out[name] = slice(start, start + width)
        start += width
    return out


#: name -> column slice of the per-lane vectors.
VEC: Final[dict[str, slice]] = _vec_offsets()
N_VEC: Final[int] = sum(w for _, w in VEC_FIELDS)
VEC_REWARD_VECTOR: Final[int] = VEC["reward_vector"].start
VEC_FORCE: Final[int] = VEC["force"].start
VEC_DAMPING: Final[int] = VEC["damping"].start
VEC_STATE: Final[int] = VEC["state"].start
