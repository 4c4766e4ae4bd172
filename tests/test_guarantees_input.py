"""Reliability guarantees for bad input: a quick ValueError that names the problem.

Named edge cases found by fuzzing (subnormal and huge speeds and steps, huge lengths,
ints of 5000 digits, wrong types, complex actions), the memory budget checked before
allocating, and CSV roads whose errors name the file and the line. The hypothesis
suites (test_properties_*.py) cover the same entry points with generated inputs.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import halfcar_env as hc
from halfcar_env.util.memory import set_memory_budget

REPO = Path(__file__).resolve().parents[1]


def _quick_value_error(fn: Callable[[], Any], *fragments: str, limit: float = 2.0) -> str:
    """``fn()`` raises ValueError within ``limit`` seconds (nothing big allocated first); its message."""
    t0 = time.perf_counter()
    with pytest.raises(ValueError) as info:
        fn()
    elapsed = time.perf_counter() - t0
    msg = str(info.value)
    assert elapsed < limit, f"took {elapsed:.2f} s to fail: {msg}"
    for f in fragments:
        assert f in msg, f"{f!r} not in {msg!r}"
    return msg


def _make(**kwargs: Any) -> Any:
    return gym.make("HalfCarRoad-v0", **kwargs)


# ------------------------------------------------------------------ 1. named edge cases

ROAD = hc.Road.iso8608("C", 20.0, seed=0)
X = hc.DEFAULT_DESIGN


@pytest.mark.parametrize(
    ("make", "fragments"),
    [
        (lambda: hc.evaluate_designs(X, ROAD, speed=1e-310), ("speed", "1e-310", "[0.1, 100] m/s")),
        (lambda: _make(speed=1e-310), ("speed", "1e-310")),
        (lambda: _make(control_dt=1e308), ("control_dt", "1e+308")),
        (lambda: _make(dt=5e-324), ("dt", "5e-324")),
        (lambda: hc.spectral_objectives(X, speed=1e100), ("speed", "1e+100")),
        (lambda: _make(actuator="semi_active", c_max=1e100), ("c_max", "1e+100")),
        (lambda: _make(max_force=1e200), ("max_force", "1e+200")),
        (lambda: _make(passive_design=[X[0], 1e20, *X[2:]]), ("passive_design", "c_s", "1e+20")),
        (lambda: _make(preview_distance=1e308), ("preview_distance", "1e+308")),
        (lambda: hc.Road.iso8608("C", 1e9, seed=0), ("segment_length", "1000000000.0", "(0, 100000] m")),
        (lambda: _make(segment_length=1e9), ("segment_length", "1000000000.0")),
        (lambda: _make(actuator_delay=10**10), ("actuator_delay", "10000000000", "<= 1000")),
        (
            lambda: gym.make_vec("HalfCarRoad-v0", num_envs=10**9, vectorization_mode="vector_entry_point"),
            ("1000000000 envs", "memory budget"),
        ),
        (lambda: hc.evaluate_designs(X, ROAD, speed=True), ("speed", "True")),
        (lambda: hc.evaluate_designs(X, ROAD, params={}), ("params", "VehicleParams", "dict")),
        (lambda: hc.evaluate_designs(X, ROAD, params="x"), ("params", "VehicleParams", "str")),
        (lambda: hc.evaluate_designs(X, ROAD, speed=10**400), ("speed",)),  # float(10**400): OverflowError before
        (lambda: hc.Road.iso8608("C", 20.0, seed=0, band=(0.011, 1e12)), ("memory budget",)),  # MemoryError before
    ],
    ids=[
        "evaluate-speed",
        "env-speed",
        "control_dt",
        "dt",
        "spectral-speed",
        "c_max",
        "max_force",
        "passive_design",
        "preview_distance",
        "road-segment",
        "env-segment",
        "actuator_delay",
        "num_envs",
        "speed-bool",
        "params-dict",
        "params-str",
        "speed-huge-int",
        "road-band",
    ],
)
def test_named_edge_cases_fail_fast_with_a_clear_message(make: Callable[[], Any], fragments: tuple[str, ...]) -> None:
    _quick_value_error(make, *fragments)


# 10**9 envs sharing one road (a fixed road, design mode) need no road tables, but
# gymnasium's batch_space of their spaces alone is tens of GB: the memory check must come
# first (it once did not: MemoryError, or the OOM killer). A child with a 3 GB
# address-space limit keeps the machine safe if it ever regresses.
_VEC_CHILD = """
import resource, sys, time
resource.setrlimit(resource.RLIMIT_AS, (3 * 1024**3, 3 * 1024**3))
import gymnasium as gym, halfcar_env
t0 = time.perf_counter()
try:
    gym.make_vec("HalfCarRoad-v0", num_envs=10**9, vectorization_mode="vector_entry_point", **{kwargs})
except BaseException as exc:
    print(type(exc).__name__, round(time.perf_counter() - t0, 2), str(exc)[:200])
"""


@pytest.mark.parametrize("kwargs", ["dict(road_seed=0)", "dict(mode='design')"])
@pytest.mark.slow
def test_num_envs_huge_with_a_shared_road(kwargs: str) -> None:
    code = _VEC_CHILD.replace("{kwargs}", kwargs)
    r = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    out = r.stdout.split()
    assert out and out[0] == "ValueError" and float(out[1]) < 2.0, (r.returncode, r.stdout, r.stderr[-3000:])
    assert "memory budget" in " ".join(out)


@pytest.mark.parametrize(
    "make",
    [
        lambda: hc.evaluate_designs(X, ROAD, speed=10**5000),
        lambda: hc.evaluate_designs([10**5000] * 6, ROAD),
        lambda: _make(segment_length=[10**5000] * 3),
        lambda: hc.Road.iso8608("C", 20.0, band=(1, 10**5000)),
        lambda: hc.spectral_objectives(X, road_class=-(10**5000)),
    ],
    ids=["speed", "designs", "segment_length", "band", "road_class"],
)
def test_a_5000_digit_int_is_named_not_refused_by_repr(make: Callable[[], Any]) -> None:
    """repr() refuses ints over 4300 digits; the message must still say what was wrong."""
    msg = _quick_value_error(make, "must be")
    assert "int_max_str_digits" not in msg and ("bits" in msg or "too long to print" in msg)


@pytest.mark.parametrize(
    ("case", "fragment"),
    [
        ("action", "action must be an array of finite numbers"),
        ("reward_weights", "reward_weights must be a dict"),
        ("reset-options", "options must be a dict"),
    ],
)
def test_a_5000_digit_int_in_the_env_is_named(case: str, fragment: str) -> None:
    """The env's messages show values with validate.shown() (repr() and reprlib.repr() refused them)."""
    env = _make(road_classes="C", segment_length=20.0, disable_env_checker=True)
    env.reset(seed=0)
    make = {
        "action": lambda: env.step([10**5000, 0]),
        "reward_weights": lambda: _make(reward_weights=[10**5000]),
        "reset-options": lambda: env.reset(options=[10**5000]),
    }[case]
    msg = _quick_value_error(make, fragment, "int too long to print")
    assert "int_max_str_digits" not in msg


@pytest.mark.parametrize("value", [np.array([1.0, 2.0]), [], 0, ""])
def test_non_dict_reward_weights_and_reset_options_are_named(value: Any) -> None:
    """Arrays were NumPy's "truth value ... is ambiguous", and [], 0, "" were taken for no value."""
    _quick_value_error(lambda: _make(reward_weights=value), "reward_weights must be a dict")
    env = _make(road_classes="C", segment_length=20.0, disable_env_checker=True)
    _quick_value_error(lambda: env.reset(options=value), "options must be a dict")
    env.reset(options={})  # an empty dict is no options


def test_memory_budget_refuses_a_long_road_before_allocating() -> None:
    set_memory_budget(10_000_000)
    try:
        msg = _quick_value_error(lambda: hc.Road.iso8608("C", 1e5, seed=0), "memory budget", "10 MB", "100000 m")
    finally:
        set_memory_budget(None)
    assert "HALFCAR_MEMORY_BUDGET" in msg
    hc.Road.iso8608("C", 1e3, seed=0)  # the default budget allows it again


def test_numpy_integer_speed_is_a_number() -> None:
    F = hc.evaluate_designs(X, ROAD, speed=np.int64(20))
    np.testing.assert_array_equal(F, hc.evaluate_designs(X, ROAD, speed=20.0))


@pytest.mark.parametrize("mode", ["single", "vector", "design"])
def test_complex_actions_are_rejected(mode: str) -> None:
    if mode == "vector":
        env = gym.make_vec(
            "HalfCarRoad-v0", num_envs=2, vectorization_mode="vector_entry_point", road_classes="C", segment_length=20.0
        )
        action = np.array([[0.5 + 0.5j, 0.0]] * 2)
    else:
        env = _make(
            road_classes="C",
            segment_length=20.0,
            disable_env_checker=True,
            **({"mode": "design"} if mode == "design" else {}),
        )
        action = np.zeros(env.action_space.shape, dtype=complex)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="complex"):
        env.step(action)
    env.step(np.real(action))  # the env still works
    env.close()


# ------------------------------------------------------------------ 2. CSV roads


@pytest.mark.parametrize(
    ("content", "line", "fragment"),
    [
        (b"distance [m],height [m]\n0,0\n1,\xff\xfe\n", 3, "not UTF-8"),
        (b"0,0\n1," + b"7" * 140_000 + b"\n", 2, "field larger than field limit"),
        (b"0,0\n1,1e308\n2,-1e308\n", 2, "outside the plausible range"),
        (b"0,0\n1,nan\n", 2, "not finite"),
        (b"0,0\n2,0\n1,0\n", 3, "not greater than the previous"),
        (b"1e10,0\n1e10,0\n", 2, "not greater than the previous"),  # 1e10 + 1e-9 == 1e10 in floats
    ],
    ids=["non-utf8", "huge-field", "huge-heights", "nan", "decreasing", "equal-at-1e10"],
)
def test_bad_csv_names_the_file_and_the_line(tmp_path: Path, content: bytes, line: int, fragment: str) -> None:
    path = tmp_path / "road.csv"
    path.write_bytes(content)
    _quick_value_error(lambda: hc.Road.from_csv(path), str(path), f"line {line}", fragment)


def test_csv_problem_of_the_whole_profile_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "road.csv"
    path.write_text("0,0\n1e200,0\n")  # every line is fine, the span is not
    _quick_value_error(lambda: hc.Road.from_csv(path), str(path), "spans")
