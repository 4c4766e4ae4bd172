"""Vehicle parameters (Table 2), the design vector (eq. 19) and its bounds (eqs. 25-30).

Geometry follows NOTES item 1: Table 2's labels are shuffled; ``a`` is the distance
from the sprung-mass centre of gravity to the front axle, ``b`` to the rear axle
and ``r`` to the seat (on the front side, since the seat attaches at ``z_s - r*theta``
like the front wheel at ``z_s - a*theta``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from typing import Any, Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .util.validate import Range, flag, positive, real, shown

STANDARD_GRAVITY: Final[float] = 9.80665  # [m/s^2] ISO 80000-3

#: Plausible range of a driving speed, checked by every entry point that takes one.
SPEED_RANGE: Final[Range] = Range(0.1, 100.0, "m/s", low_inclusive=True)
#: Plausible range of a Newmark time step (the time-step check narrows it per model).
DT_RANGE: Final[Range] = Range(1e-6, 0.1, "s", low_inclusive=True)

#: Names of the six design variables of eq. (19), in order.
DESIGN_NAMES: Final[tuple[str, ...]] = ("k_s", "c_s", "k_f", "c_f", "k_r", "c_r")
#: Units of the design variables, in the same order.
DESIGN_UNITS: Final[tuple[str, ...]] = ("N/m", "N s/m", "N/m", "N s/m", "N/m", "N s/m")

#: Lower bounds of eqs. (25)-(30): [k_s, c_s, k_f, c_f, k_r, c_r].
DESIGN_LOWER: Final[NDArray[np.float64]] = np.array(
    [8_756.0, 350.0, 35_025.0, 875.0, 35_025.0, 875.0]
)
#: Upper bounds of eqs. (25)-(30).
DESIGN_UPPER: Final[NDArray[np.float64]] = np.array(
    [87_563.0, 8_756.0, 175_127.0, 14_010.0, 175_127.0, 14_010.0]
)
DESIGN_LOWER.flags.writeable = False
DESIGN_UPPER.flags.writeable = False

#: The paper's Table 3 designs A-D (A and C coincide), [k_s, c_s, k_f, c_f, k_r, c_r].
PAPER_DESIGNS: Final[dict[str, tuple[float, ...]]] = {
    "A": (40477.62, 350.00, 50285.53, 3849.29, 35025.00, 1169.51),
    "B": (40521.98, 2497.55, 50154.66, 1915.35, 35025.00, 875.00),
    "C": (40477.62, 350.00, 50285.53, 3849.29, 35025.00, 1169.51),
    "D": (40476.62, 6250.94, 50732.73, 875.00, 35025.00, 1838.14),
}
#: The paper's Table 3 objectives [f1 (m/s^2), f2 (m), f3 (m)] for designs A-D.
PAPER_OBJECTIVES: Final[dict[str, tuple[float, float, float]]] = {
    "A": (0.02221, 0.00164, 0.00125),
    "B": (0.02512, 0.00141, 0.00125),
    "C": (0.02221, 0.00164, 0.00125),
    "D": (0.03240, 0.00162, 0.00117),
}

#: Designs must stay within this factor of the box of eqs. (25)-(30) even when the
#: bounds are not enforced (``check_bounds=False``): far outside it the responses
#: overflow float64 or the time step cannot resolve the model.
PLAUSIBLE_FACTOR: Final[float] = 100.0

#: A documented mid-range passive design: the centre of the design box.
DEFAULT_DESIGN: Final[NDArray[np.float64]] = 0.5 * (DESIGN_LOWER + DESIGN_UPPER)
DEFAULT_DESIGN.flags.writeable = False


def _param(default: float, rng: Range) -> Any:
    """A VehicleParams field with its plausible range (checked in ``__post_init__``)."""
    return field(default=default, metadata={"range": rng})


# Masses and the inertia are bounded below too: k / m of a 1e-310 kg mass overflows the
# natural frequencies (no car has a part lighter than 10 g).
_MASS, _INERTIA = Range(0.01, 1e5, "kg", low_inclusive=True), Range(0.01, 1e6, "kg m^2", low_inclusive=True)
_STIFF, _DAMP, _ARM = Range(0.0, 1e9, "N/m"), Range(0.0, 1e7, "N s/m"), Range(0.0, 20.0, "m")


@dataclass(frozen=True)
class VehicleParams:
    """Fixed parameters of the half-vehicle model (Table 2, SI units).

    The nonlinear elements (issue 12) are all off by default, and then the model is
    exactly the paper's linear one: ``tire_liftoff`` (a tire pushes, never pulls),
    bump stops (``bump_stop_stiffness`` beyond ``bump_stop_travel`` of suspension
    travel, in compression and in rebound alike), an asymmetric damper
    (``damper_rebound_ratio``: rebound / compression damping of the front and rear
    suspension dampers) and a progressive spring (``spring_progressive``: a cubic term
    ``k3 delta^3`` on the front and rear suspension springs).
    """

    m_c: float = _param(132.0, _MASS)  # [kg] seat and driver mass
    m_s: float = _param(2040.0, _MASS)  # [kg] sprung mass
    I_s: float = _param(4630.0, _INERTIA)  # [kg m^2] pitch moment of inertia of the sprung mass
    m_tf: float = _param(44.0, _MASS)  # [kg] front wheel (unsprung) mass
    m_tr: float = _param(44.0, _MASS)  # [kg] rear wheel (unsprung) mass
    k_tf: float = _param(262_700.0, _STIFF)  # [N/m] front tire stiffness
    k_tr: float = _param(262_700.0, _STIFF)  # [N/m] rear tire stiffness
    c_tf: float = _param(876.0, _DAMP)  # [N s/m] front tire damping
    c_tr: float = _param(876.0, _DAMP)  # [N s/m] rear tire damping
    a: float = _param(1.01, _ARM)  # [m] sprung-mass CG to front axle (NOTES item 1)
    b: float = _param(2.03, _ARM)  # [m] sprung-mass CG to rear axle
    r: float = _param(0.25, _ARM)  # [m] sprung-mass CG to seat, front side
    g: float = _param(STANDARD_GRAVITY, Range(0.0, 100.0, "m/s^2"))  # [m/s^2] gravity, for static loads only
    tire_liftoff: bool = field(default=False, metadata={"range": None})  # a tire leaves the road instead of pulling
    bump_stop_travel: float = _param(0.0, Range(0.0, 1.0, "m", low_inclusive=True))  # [m] 0: no bump stops
    bump_stop_stiffness: float = _param(0.0, Range(0.0, 1e9, "N/m", low_inclusive=True))  # [N/m]
    damper_rebound_ratio: float = _param(1.0, Range(0.05, 20.0))  # [-] 1: a linear damper
    spring_progressive: float = _param(0.0, Range(0.0, 1e12, "N/m^3", low_inclusive=True))  # [N/m^3] k3

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.metadata["range"] is None:
                flag(f"VehicleParams.{f.name}", value)
            else:
                real(f"VehicleParams.{f.name}", value, f.metadata["range"])

    @property
    def nonlinear(self) -> bool:
        """Whether any nonlinear element is on (else the kernels run the linear model)."""
        return bool(self.tire_liftoff or (self.bump_stop_travel > 0.0 and self.bump_stop_stiffness > 0.0)
                    or self.damper_rebound_ratio != 1.0 or self.spring_progressive > 0.0)  # fmt: skip

    @property
    def wheelbase(self) -> float:
        """a + b [m]; the rear wheel's lag is wheelbase / speed, eq. (20)."""
        return self.a + self.b

    @property
    def mass_diagonal(self) -> NDArray[np.float64]:
        """Diagonal of the mass matrix, eq. (10) [kg, kg, kg m^2, kg, kg]."""
        return np.array([self.m_c, self.m_s, self.I_s, self.m_tf, self.m_tr])

    @property
    def static_wheel_loads(self) -> tuple[float, float]:
        """Static (front, rear) tire loads [N] (:func:`static_wheel_loads`)."""
        return static_wheel_loads(self.m_c, self.m_s, self.m_tf, self.m_tr, self.a, self.b, self.r, self.g)

    def with_changes(self, **changes: Any) -> VehicleParams:
        """A copy with some fields replaced (the dataclass is frozen)."""
        return replace(self, **changes)


def static_wheel_loads(m_c: float, m_s: float, m_tf: float, m_tr: float,
                       a: float, b: float, r: float,
                       g: float = STANDARD_GRAVITY) -> tuple[float, float]:
    """Static tire loads ``(front, rear)`` [N] at equilibrium.

    The body weight acts at the CG and the seat weight at ``r`` ahead of it
    (towards the front axle, the side of ``z_s - r*theta``). Moments about
    the rear axle give the front suspension load
    ``g*(m_s*b + m_c*(b + r))/(a + b)``; the rear follows from vertical
    balance. Each tire also carries its own wheel mass.
    """
    m_c_ = positive("m_c", m_c, "kg", allow_zero=True)
    m_s_ = positive("m_s", m_s, "kg")
    m_tf_ = positive("m_tf", m_tf, "kg", allow_zero=True)
    m_tr_ = positive("m_tr", m_tr, "kg", allow_zero=True)
    a_, b_, g_ = positive("a", a, "m"), positive("b", b, "m"), positive("g", g, "m/s^2")
    # A seat outside the wheelbase could unload an axle: not a half-car we model.
    r_ = real("r (-b <= r <= a)", r, Range(-b_, a_, "m", low_inclusive=True))
    wheelbase = a_ + b_
    front_susp = g_ * (m_s_ * b_ + m_c_ * (b_ + r_)) / wheelbase
    rear_susp = g_ * (m_s_ * a_ + m_c_ * (a_ - r_)) / wheelbase
    return front_susp + m_tf_ * g_, rear_susp + m_tr_ * g_



def as_params(value: object, name: str = "params") -> VehicleParams:
    """``value`` if it is a :class:`VehicleParams`, a default one for None; ValueError otherwise."""
    if value is None:
        return VehicleParams()
    if not isinstance(value, VehicleParams):
        raise ValueError(f"{name} must be a halfcar_env.VehicleParams or None, got {type(value).__name__}")
    return value


def as_design_array(designs: ArrayLike, *, check_bounds: bool = True) -> NDArray[np.float64]:
    """Validate designs and return them as a C-contiguous (n, 6) float64 array.

    A single design of shape (6,) becomes (1, 6). Raises ``ValueError`` for a wrong
    shape, a non-finite entry, or (with ``check_bounds``) a value outside eqs. (25)-(30).
    """
    if np.iscomplexobj(designs):
        raise ValueError("designs must be real numbers, got complex values")
    try:
        X = np.asarray(designs, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an int beyond float64
        raise ValueError(f"designs must be numbers [k_s, c_s, k_f, c_f, k_r, c_r] (eq. 19), got {shown(designs)}") from None
    if X.ndim == 1:
        X = X[None, :]
    if X.ndim != 2 or X.shape[1] != 6:
        raise ValueError(
            f"designs must have shape (6,) or (n, 6) as [k_s, c_s, k_f, c_f, k_r, c_r] "
            f"(eq. 19); got shape {np.shape(designs)}"
        )
    if X.shape[0] == 0:
        raise ValueError("designs is empty: pass at least one design of 6 values")
    bad = ~np.isfinite(X)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise ValueError(f"design {i} has a non-finite {DESIGN_NAMES[j]} = {X[i, j]!r}")
    if check_bounds:
        tol = 1e-9 * (DESIGN_UPPER - DESIGN_LOWER)
        lower, upper, what = DESIGN_LOWER - tol, DESIGN_UPPER + tol, "the bounds of eqs. (25)-(30)"
    else:
        lower, upper = DESIGN_LOWER / PLAUSIBLE_FACTOR, DESIGN_UPPER * PLAUSIBLE_FACTOR
        what = f"the plausible range ({PLAUSIBLE_FACTOR:g}x the box of eqs. 25-30)"
    bad = (X < lower) | (X > upper)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise ValueError(
            f"design {i}: {DESIGN_NAMES[j]} = {X[i, j]:g} {DESIGN_UNITS[j]} is outside "
            f"{what}, [{lower[j]:g}, {upper[j]:g}]"
        )
    return np.ascontiguousarray(X)


def design_from_unit(u: ArrayLike) -> NDArray[np.float64]:
    """Map actions in [-1, 1]^6 linearly onto the design box (0 -> its centre)."""
    u = np.clip(np.asarray(u, dtype=np.float64), -1.0, 1.0)
    return DEFAULT_DESIGN + 0.5 * u * (DESIGN_UPPER - DESIGN_LOWER)


def design_to_unit(x: ArrayLike) -> NDArray[np.float64]:
    """Inverse of :func:`design_from_unit`."""
    x = np.asarray(x, dtype=np.float64)
    return 2.0 * (x - DEFAULT_DESIGN) / (DESIGN_UPPER - DESIGN_LOWER)
