"""Property-based tests of the env: actions, gym.make kwargs and reset options.

See property_support for the property (finite numbers or a ValueError, nothing else).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st
from property_support import (
    FEW,
    HUGE_INTS,
    MANY,
    OPTIONS,
    PLAUSIBLE,
    ROAD,
    SMALL,
    SOME,
    _settings,
    action_strategy,
    assert_finite,
    assert_step_finite,
    floats_any,
    junk,
    one_bad,
    opaque,
    outcome,
)

import halfcar_env as hc
from halfcar_env.envs.config import RESET_OPTIONS, EnvConfig
from halfcar_env.envs.single import HalfCarRoadEnv


@pytest.fixture(scope="module")
def envs() -> Iterator[dict[str, Any]]:
    """One control, one design and one native vector env (3 cars), shared by the examples."""
    made = {
        "single": gym.make("HalfCarRoad-v0", **SMALL),
        "design": gym.make("HalfCarRoad-v0", mode="design", **SMALL),
        "vector": gym.make_vec("HalfCarRoad-v0", num_envs=3, vectorization_mode="vector_entry_point", **SMALL),
    }
    for env in made.values():
        env.reset(seed=0)
    yield made
    for env in made.values():
        env.close()


# ------------------------------------------------------------------ env actions


def _step_env(env: Any, action: Any) -> None:
    ok, res = outcome(lambda: env.step(action), "action")
    if ok:
        assert_step_finite(res)
        if res[2] or res[3]:
            env.reset()


@_settings(MANY)
@given(action=action_strategy((2,)))
@example(action=np.array([1j, 0.0]))
@example(action=[1 + 0j, 0.0])
@example(action=np.array([np.nan, 0.0]))
@example(action=[1e308, -1e308])
@example(action=np.array(["a", "b"]))
@example(action=[True, False])
@example(action=np.zeros((1, 2)))
@example(action=None)
@example(action=[10**400, 0])  # was OverflowError (fixed in envs/single.py as_action)
def test_control_actions(envs: dict[str, Any], action: Any) -> None:
    _step_env(envs["single"], action)


@_settings(SOME)
@given(action=action_strategy((6,)))
@example(action=np.zeros(6, dtype=complex))
@example(action=[np.inf] * 6)
@example(action=np.full(6, 1e300))
@example(action=np.array([10**400] * 6, dtype=object))
def test_design_actions(envs: dict[str, Any], action: Any) -> None:
    _step_env(envs["design"], action)


@_settings(SOME)
@given(action=action_strategy((3, 2)))
@example(action=np.zeros((3, 2), dtype=complex))
@example(action=np.zeros((2, 3)))
@example(action=[[np.nan, 0.0]] * 3)
@example(action=[[0, -(10**400)]] * 3)
def test_vector_actions(envs: dict[str, Any], action: Any) -> None:
    ok, res = outcome(lambda: envs["vector"].step(action), "action")
    if ok:
        assert_step_finite(res)


@pytest.mark.parametrize("kind", ["single", "design", "vector"])
def test_actions_of_huge_ints(envs: dict[str, Any], kind: str) -> None:
    """float(10**400) is an OverflowError; the env's promise is a ValueError (found by the fuzzing)."""
    action = {"single": [10**400, 0], "design": [10**400] * 6, "vector": [[10**400, 0]] * 3}[kind]
    with pytest.raises(ValueError):
        envs[kind].step(action)


def test_actions_are_not_read_as_other_types(envs: dict[str, Any]) -> None:
    """Strings, bools and complex numbers are rejected, not converted."""
    for env, shape in ((envs["single"], (2,)), (envs["design"], (6,)), (envs["vector"], (3, 2))):
        for bad in (np.zeros(shape, complex), np.zeros(shape, bool), np.full(shape, "0.5")):
            with pytest.raises(ValueError):
                env.step(bad)


# ------------------------------------------------------------------ env kwargs

# and values that must be rejected (the wild part of a draw); "human" rendering is gymnasium's, left out
BAD_OPTION_VALUES = st.one_of(
    junk,
    st.sampled_from(
        ["ansi", "Control", "", "ABCZ", {"effort": -1.0}, {"junk": 1.0}, {}, "x", [1.0] * 7, [0.0] * 6, 0, 1001, 2**63]
    ),
)
# an option added later is at least fuzzed with bad values (and test_every_option_is_fuzzed says so)
wild_kwargs = st.dictionaries(
    st.sampled_from([*OPTIONS, "junk", "Speed"]),
    BAD_OPTION_VALUES,
    min_size=1,
    max_size=2,
).flatmap(
    lambda wild: st.fixed_dictionaries(
        {}, optional={k: v for k, v in PLAUSIBLE.items() if k in OPTIONS and k not in wild}
    ).map(lambda plausible: {**SMALL, **plausible, **wild})
)
plausible_kwargs = st.fixed_dictionaries({}, optional={k: v for k, v in PLAUSIBLE.items() if k in OPTIONS}).map(
    lambda plausible: {**SMALL, **plausible}
)
# half the draws without a wild value, so that accepted configurations are explored too
env_kwargs = st.one_of(opaque(plausible_kwargs), opaque(wild_kwargs))


def test_every_option_is_fuzzed_with_plausible_values() -> None:
    missing = set(OPTIONS) - set(PLAUSIBLE)
    assert not missing, f"give the new env option(s) {sorted(missing)} a strategy in PLAUSIBLE"


def _make_env(kwargs: dict[str, Any]) -> Any:
    """What users call, ``gym.make``, unless gymnasium itself fails on ``render_mode`` (it reads
    it first: a non-string is an AttributeError, a '%' a TypeError in its warning): then the class."""
    render = kwargs.get("render_mode")
    if render is None or (isinstance(render, str) and "%" not in render):
        with warnings.catch_warnings():  # gymnasium's warning about a render_mode the env then rejects
            warnings.filterwarnings("ignore", message=".*render_mode", category=UserWarning)
            return gym.make("HalfCarRoad-v0", disable_env_checker=True, **kwargs)
    return HalfCarRoadEnv(**kwargs)


@_settings(MANY)
@given(kwargs=env_kwargs)
@example(kwargs={"speed": 1e-310})
@example(kwargs={"control_dt": 1e308})
@example(kwargs={"dt": 5e-324})
@example(kwargs={"actuator": "semi_active", "c_max": 1e100})
@example(kwargs={"max_force": 1e200})
@example(kwargs={"preview_distance": 1e308})
@example(kwargs={"segment_length": 1e9})
@example(kwargs={"actuator_delay": 10**10})
@example(kwargs={"speed": 10**400})  # was OverflowError (float(int))
@example(kwargs={"passive_design": [10**400] * 6})  # was OverflowError (as_design_array)
@example(kwargs={"segment_length": [10**400]})
@example(kwargs={"reward_weights": {"effort": -(10**400)}})
@example(kwargs={"mode": np.array([1, 2])})
@example(kwargs={"reward_weights": np.array([1.0, 2.0])})
@example(kwargs={"junk": 1})
@example(kwargs={"render_mode": "%"})  # gymnasium's own warning fails on it (TypeError): the class is used
@example(kwargs={"speed": 1.0, "dt": 1e-6})  # accepted; a 20 m road needs 2e7 + 1 samples (skipped)
@pytest.mark.slow
def test_env_kwargs(kwargs: dict[str, Any]) -> None:
    ok, env = outcome(lambda: _make_env(kwargs), "kwargs")
    if not ok:
        return
    cfg = env.unwrapped.config
    if ROAD.length / cfg.speed / cfg.dt > 2e6:
        return  # accepted, but too long a run for a property test
    # a 20 m road whatever the options say; a ValueError is allowed (e.g. road_events too sharp for dt,
    # which only the road's band reveals)
    ok, res = outcome(lambda: env.reset(seed=0, options={"road": ROAD}), "reset")
    if not ok:
        return
    assert_finite(res, "reset")
    for sign in (1.0, -1.0):
        action = sign * np.ones(env.action_space.shape)
        ok, res = outcome(lambda: env.step(action))  # noqa: B023 - called at once
        assert ok, f"an accepted config failed its first steps: {res}"
        assert_step_finite(res)
        if res[2] or res[3]:
            break
    env.close()


@pytest.mark.parametrize("max_force", [1e-200, 1e-160, 1e-4, 0.0, -1.0])
def test_tiny_max_force_is_rejected(max_force: float) -> None:
    """Found by the fuzzing: the effort weight w / max_force**2 divided by zero below ~1e-162 N
    and was inf below ~1e-154 N; max_force's range now starts at 1 mN."""
    with pytest.raises(ValueError, match=r"max_force must be a finite number in \[0.001, 100000\] N"):
        HalfCarRoadEnv(max_force=max_force, **SMALL)


def test_smallest_max_force_gives_finite_rewards() -> None:
    env = HalfCarRoadEnv(max_force=1e-3, reward_weights={"effort": 1e6}, **SMALL)
    env.reset(seed=0)
    for sign in (1.0, -1.0):
        res = env.step(sign * np.ones(2))
        assert_step_finite(res)
        assert res[1] < 0.0  # the effort term is there, and finite


@_settings(FEW)
@given(kwargs=env_kwargs, num_envs=st.one_of(st.integers(1, 3), st.integers(1, 3), junk, st.sampled_from(HUGE_INTS)))
@example(kwargs={"mode": "design", **SMALL}, num_envs=10**10)
@example(kwargs={"randomize": {"m_s": (0.8, 1.2)}, **SMALL}, num_envs=2)
@example(kwargs={"speed": 1e-310}, num_envs=2)
def test_vector_env_kwargs(kwargs: dict[str, Any], num_envs: Any) -> None:
    """The native vector env takes the same options (and num_envs) with the same promise."""
    if not isinstance(kwargs.get("render_mode"), (str, type(None))) or "%" in str(kwargs.get("render_mode")):
        kwargs = {**kwargs, "render_mode": None}  # gymnasium's make_vec reads it first (not ours)

    def make() -> Any:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*render_mode", category=UserWarning)
            return gym.make_vec("HalfCarRoad-v0", num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)

    ok, cfg = outcome(lambda: EnvConfig.from_kwargs(**kwargs))
    if ok and (cfg.road_samples() > 200_000 or cfg.road_samples() * cfg.preview_points > 2e7):
        return  # accepted, but too long a road for a property test (the vector env builds it at once)
    ok, env = outcome(make, "kwargs")
    if not ok:
        return
    ok, res = outcome(lambda: env.reset(seed=0), "reset")
    if ok:
        assert_finite(res, "reset")
        ok, res = outcome(lambda: env.step(np.ones(env.action_space.shape)))
        assert ok, f"an accepted vector config failed its first step: {res}"
        assert_step_finite(res)
    env.close()


def test_unknown_option_is_type_and_value_error() -> None:
    from halfcar_env.envs.config import UnknownOptionError

    with pytest.raises(UnknownOptionError) as info:
        HalfCarRoadEnv(wheels=4)
    assert isinstance(info.value, TypeError) and isinstance(info.value, ValueError)
    assert "wheels" in str(info.value)


# ------------------------------------------------------------------ reset options

MEASURED = hc.Road.from_samples([0.0, 1.0, 2.5], [0.0, 0.01, 0.0])
VALID_RESET = {
    "road": st.sampled_from([ROAD, MEASURED]),
    "seed": st.one_of(st.integers(0, 2**63 - 1), st.none()),
    "road_classes": st.one_of(st.text(alphabet="ABCDEFGHabc", min_size=1, max_size=2), st.sampled_from([["A", "b"]])),
    "segment_length": st.floats(0.5, 30.0),
    "speed": st.floats(0.1, 100.0),
}
BAD_RESET = {
    "road": st.one_of(st.sampled_from(["C", None, 3]), junk),
    "seed": st.one_of(st.integers(max_value=-1), st.integers(min_value=2**63), st.booleans(), floats_any),
    "road_classes": st.one_of(st.sampled_from(["", "I", "Az", ["A", 1]]), junk),
    "segment_length": st.one_of(st.sampled_from([1e9, 1e308, 1e-310, 0.01, -1.0, [1.0] * 5]), junk),
    "speed": st.one_of(st.sampled_from([1e-310, 1e308, 10**400, 0.0, -1.0]), junk),
}
# consistent sets of options (a road, or what to synthesise), one of them sometimes bad; or junk
reset_option_sets = st.sampled_from(
    [
        ("road",),
        ("road", "speed"),
        ("seed",),
        ("speed",),
        ("seed", "speed"),
        ("road_classes",),
        ("road_classes", "segment_length", "seed"),
        ("segment_length",),
        ("road", "seed"),
    ]
)
reset_options = st.one_of(
    reset_option_sets.flatmap(lambda keys: one_bad({k: VALID_RESET[k] for k in keys}, BAD_RESET)),
    reset_option_sets.flatmap(lambda keys: one_bad({k: VALID_RESET[k] for k in keys}, BAD_RESET)),
    st.dictionaries(st.sampled_from([*RESET_OPTIONS, "junk", 3]), junk, max_size=3),
    junk,
)


@_settings(SOME)
@given(options=reset_options, kind=st.sampled_from(["single", "design", "vector"]))
@example(options={"road": ROAD, "seed": 1}, kind="single")
@example(options={"segment_length": 1e9}, kind="single")
@example(options={"speed": 10**400}, kind="design")
@example(options=np.array([1, 2]), kind="single")  # was NumPy's "truth value of an array is ambiguous"
@example(options=[], kind="vector")  # was accepted as no options
@example(options=[10**5000], kind="single")  # repr() refused the int
@example(options="road", kind="single")
def test_reset_options(envs: dict[str, Any], options: Any, kind: str) -> None:
    env = envs[kind]
    ok, res = outcome(lambda: env.reset(seed=1, options=options), "options")
    if ok:
        assert_finite(res, "reset")
        ok, res = outcome(lambda: env.step(env.action_space.sample()))
        assert ok, f"a step after an accepted reset failed: {res}"
        assert_step_finite(res)
    env.reset(seed=0)  # back to the 20 m default road


