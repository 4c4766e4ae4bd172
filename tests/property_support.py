"""Shared strategies and checks of the property-based tests (hypothesis): every bad input is a ValueError, every accepted one finite.

The property, for each public entry point: it either returns finite numbers or raises
``ValueError`` (the env's ``UnknownOptionError`` is a TypeError *and* a ValueError).
Anything else -- OverflowError, ZeroDivisionError, MemoryError, KeyError, IndexError,
AttributeError, csv.Error, UnicodeDecodeError, a RuntimeWarning or FloatingPointError
from NumPy -- is a bug. Inputs mix plausible values (so that accepted inputs are
explored too) with NaN, infinities, subnormals, huge ints, complex numbers, bools,
strings, None, lists and wrong shapes. Roads are short (20 m) and the environments
are built once per module, so the whole file runs in seconds.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
from hypothesis import HealthCheck, event, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import halfcar_env as hc
from halfcar_env.envs.config import env_options

SMALL = {"road_classes": "C", "segment_length": 20.0}

ROAD = hc.Road.iso8608("C", 20.0, seed=0)
# examples per property (each draws one input and makes at most a few env steps);
# HALFCAR_PROPERTY_SCALE=20 runs 20 times as many (a longer hunt, minutes)
_SCALE = float(os.environ.get("HALFCAR_PROPERTY_SCALE", "1"))
FEW, SOME, MANY = (max(1, int(n * _SCALE)) for n in (100, 200, 300))




def _settings(n: int) -> Any:
    """``n`` examples, the same ones on every run (a longer hunt, HALFCAR_PROPERTY_SCALE > 1, draws new ones)."""
    return settings(
        max_examples=n,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow],
        database=None,
        derandomize=_SCALE == 1,
    )


def outcome(fn: Callable[[], Any], label: str = "") -> tuple[bool, Any]:
    """(True, result) or (False, the ValueError); any other exception propagates, and so does a
    RuntimeWarning raised in halfcar_env (NumPy's overflow / invalid-value warnings).

    With ``label``, the outcome is counted in hypothesis' statistics (``--hypothesis-show-statistics``).
    """
    with warnings.catch_warnings():  # as setup.cfg: NumPy's overflow/invalid warnings in our code are errors
        warnings.filterwarnings("error", category=RuntimeWarning, module=r"halfcar_env(\.|$)")
        try:
            result = True, fn()
        except ValueError as exc:
            msg = str(exc)
            assert msg.strip(), "a ValueError must say what is wrong"
            # the message names the input: not repr()'s refusal of a 5000-digit int, not a page of text
            # (gym.make appends every kwarg to an unknown-option error: not counted)
            own = msg.split(" was raised from the environment creator")[0]
            assert "int_max_str_digits" not in msg and len(own) < 2000, msg[:300]
            result = False, exc
    if label:
        event(f"{label}: {'accepted' if result[0] else 'ValueError'}")
    return result


def _finite_leaves(obj: Any, where: str = "") -> Iterator[tuple[str, Any]]:
    """Every number / numeric array inside nested dicts, lists and tuples."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _finite_leaves(v, f"{where}[{k!r}]")
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            yield from _finite_leaves(v, f"{where}[{i}]")
    elif isinstance(obj, np.ndarray):
        if obj.dtype.kind in "fc":
            yield where, obj
        elif obj.dtype == object:
            for i, v in enumerate(obj.ravel()):
                yield from _finite_leaves(v, f"{where}[{i}]")
    elif isinstance(obj, (float, np.floating)):
        yield where, obj


def assert_finite(obj: Any, what: str) -> None:
    for where, value in _finite_leaves(obj):
        assert np.all(np.isfinite(value)), f"{what}{where} is not finite: {value!r}"


def assert_step_finite(result: tuple[Any, ...]) -> None:
    obs, reward, terminated, truncated, info = result
    assert_finite(obs, "obs")
    assert_finite(reward, "reward")
    assert_finite(info, "info")


# ------------------------------------------------------------------ strategies

EXTREME_FLOATS = [
    0.0,
    -0.0,
    1e-310,
    5e-324,
    1e-300,
    1e308,
    -1e308,
    1.7976931348623157e308,
    1e100,
    -1.0,
    float("nan"),
    float("inf"),
    -float("inf"),
]
HUGE_INTS = [2**63, 2**64, -(2**63) - 1, 10**10, 10**400, -(10**400)]

floats_any = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(EXTREME_FLOATS))
numpy_scalars = st.one_of(
    st.floats(-1e6, 1e6).map(np.float64),
    st.floats(-1e4, 1e4, width=32).map(np.float32),
    st.integers(-(2**31), 2**31).map(np.int64),
    st.booleans().map(np.bool_),
)


def _scalars() -> st.SearchStrategy[Any]:
    # ints beyond float64's range included: float(10**400) is an OverflowError
    ints = st.one_of(st.integers(min_value=-(2**70), max_value=2**70), st.sampled_from(HUGE_INTS))
    return st.one_of(
        floats_any,
        ints,
        st.booleans(),
        st.none(),
        st.complex_numbers(max_magnitude=1e10),
        st.text(max_size=6),
        numpy_scalars,
    )


def _junk(scalars: st.SearchStrategy[Any]) -> st.SearchStrategy[Any]:
    return st.one_of(
        scalars,
        st.lists(scalars, max_size=7),
        st.lists(st.lists(st.floats(-2, 2), max_size=3), max_size=3),  # ragged or nested
        st.dictionaries(st.text(max_size=3), scalars, max_size=2),
        st.sampled_from([(), [], {}, b"\xff", object(), np.array([]), np.zeros((2, 2)), slice(1)]),
    )


def opaque(strategy: st.SearchStrategy[Any]) -> st.SearchStrategy[Any]:
    """``strategy`` as one branch: hypothesis flattens nested ``one_of``'s, so ``one_of(valid, junk)``
    would otherwise draw junk's many branches far more often than ``valid``."""
    return st.just(None).flatmap(lambda _: strategy)


scalars = _scalars()
junk = opaque(_junk(scalars))


def action_strategy(shape: tuple[int, ...]) -> st.SearchStrategy[Any]:
    """Mostly the right shape with plausible to absurd values, plus junk of every kind."""
    dtypes = st.sampled_from(
        [
            np.float64,
            np.float32,
            np.float16,
            np.int64,
            np.int8,
            np.uint8,
            np.bool_,
            np.complex128,
            np.dtype("U3"),
            np.dtype(object),
        ]
    )
    right = hnp.arrays(np.float64, shape, elements=st.floats(-1.5, 1.5))
    wild = hnp.arrays(np.float64, shape, elements=floats_any)
    typed = dtypes.flatmap(
        lambda dt: hnp.arrays(dt, shape) if dt != np.dtype(object) else hnp.arrays(dt, shape, elements=scalars)
    )
    shapes = hnp.arrays(
        np.float64, hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=7), elements=st.floats(-1, 1)
    )
    as_list = hnp.arrays(np.float64, shape, elements=floats_any).map(lambda a: a.tolist())
    mixed = st.lists(scalars, min_size=shape[-1], max_size=shape[-1]) if len(shape) == 1 else junk
    return st.one_of(right, right, wild, typed, shapes, as_list, mixed, junk)



# ------------------------------------------------------------------ plausible env options

OPTIONS = env_options()
DESIGN_BOX = [(lo / 100.0, hi * 100.0) for lo, hi in zip(hc.DESIGN_LOWER, hc.DESIGN_UPPER)]
PLAUSIBLE: dict[str, st.SearchStrategy[Any]] = {
    "mode": st.sampled_from(["control", "design"]),
    "actuator": st.sampled_from(["active", "semi_active"]),
    "observation": st.sampled_from(["sensors", "full_state"]),
    "preview_distance": st.floats(0.0, 100.0),
    "preview_points": st.integers(1, 1000),
    "control_dt": st.sampled_from([0.01, 0.002, 0.001, 0.005, 0.02, 0.0105]),
    "dt": st.sampled_from([1e-3, 5e-4, 2e-4, 1e-4, 2e-3, 3e-3, 1e-6]),
    "max_force": st.floats(1e-3, 1e5),
    "c_min": st.floats(0.0, 5e4),
    "c_max": st.floats(5e4, 1e5),
    "actuator_lag": st.floats(0.0, 10.0),
    "actuator_delay": st.integers(0, 1000),
    "passive_design": st.tuples(*(st.floats(lo, hi) for lo, hi in DESIGN_BOX)).map(list),
    "road_classes": st.text(alphabet="ABCDEFGHabc", min_size=1, max_size=3),
    "segment_length": st.floats(0.5, 1e5),
    "speed": st.floats(0.1, 100.0),
    "road_seed": st.one_of(st.none(), st.integers(0, 2**63 - 1)),
    "vary_road": st.one_of(st.booleans(), st.none()),
    "road_bank": st.sampled_from([0, 0, 2, 7]),  # built at a reset without options["road"]: kept small
    "road_bank_seed": st.integers(0, 2**63 - 1),
    "reward_weights": st.dictionaries(
        st.sampled_from(["seat_acc", "tire_front", "tire_rear", "effort"]), st.floats(0.0, 1e6), max_size=4
    ),
    "travel_limit": st.floats(1e-4, 1.0),
    "terminate_on_limit": st.booleans(),
    "params": st.sampled_from(
        [
            None,
            hc.VehicleParams(),
            {"m_s": 2200.0},
            {"tire_liftoff": True},
            {"bump_stop_travel": 0.05, "bump_stop_stiffness": 1e6},
        ]
    ),
    "road_events": st.lists(
        st.one_of(
            st.fixed_dictionaries(
                {
                    "kind": st.just("bump"),
                    "height": st.floats(-0.1, 0.1),
                    "length": st.floats(0.05, 5.0),
                    "position": st.floats(0.0, 15.0),
                }
            ),
            st.fixed_dictionaries(
                {"kind": st.just("sine"), "amplitude": st.floats(1e-4, 0.05), "wavelength": st.floats(0.1, 10.0)}
            ),
        ),
        max_size=2,
    ),
    "randomize": st.dictionaries(
        st.sampled_from(["m_s", "m_c", "k_tf", "c_tr", "damper_rebound_ratio"]),
        st.tuples(st.floats(0.5, 1.0), st.floats(1.0, 2.0)),
        max_size=2,
    ),
    "sensor_noise": st.floats(0.0, 1.0),
    "sensor_bias": st.floats(0.0, 1.0),
    "observation_delay": st.integers(0, 20),
    "speed_profile": st.one_of(
        st.none(),
        st.lists(
            st.tuples(st.floats(0.0, 10.0), st.floats(0.1, 100.0)), min_size=1, max_size=4, unique_by=lambda k: k[0]
        ).map(sorted),
    ),
    "road_precision": st.sampled_from(["float32", "float64"]),
    "run_in": st.one_of(st.just(0.0), st.floats(0.0, 30.0)),  # > 0: design mode only
    "render_mode": st.sampled_from([None, "rgb_array"]),
}


def one_bad(
    valid: dict[str, st.SearchStrategy[Any]], bad: dict[str, st.SearchStrategy[Any]]
) -> st.SearchStrategy[dict[str, Any]]:
    """Arguments that are all plausible, or with one (sometimes several) drawn from ``bad``."""
    names = list(valid)
    single = st.sampled_from([None, None, *names]).flatmap(
        lambda k: st.fixed_dictionaries({n: bad[n] if n == k else valid[n] for n in names})
    )
    several = st.fixed_dictionaries({n: st.one_of(opaque(valid[n]), opaque(bad[n])) for n in names})
    return st.one_of(single, single, single, several)

