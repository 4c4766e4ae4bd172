"""Property-based tests of the core: evaluate_designs, spectral_objectives, VehicleParams, roads, CSV files.

See property_support for the property (finite numbers or a ValueError, nothing else).
"""

from __future__ import annotations

import inspect
import math
import os
import tempfile
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from property_support import (
    FEW,
    MANY,
    ROAD,
    SMALL,
    SOME,
    _settings,
    assert_finite,
    assert_step_finite,
    floats_any,
    junk,
    one_bad,
    opaque,
    outcome,
    scalars,
)

import halfcar_env as hc
from halfcar_env.envs.single import HalfCarRoadEnv
from halfcar_env.util.memory import set_memory_budget


@pytest.fixture(scope="module")
def csv_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("csv")


# ------------------------------------------------------------------ core evaluation



box_designs = hnp.arrays(np.float64, st.tuples(st.integers(1, 3), st.just(6)), elements=st.floats(0.0, 1.0)).map(
    lambda u: hc.DESIGN_LOWER + u * (hc.DESIGN_UPPER - hc.DESIGN_LOWER)
)
wide_designs = hnp.arrays(np.float64, st.tuples(st.integers(1, 2), st.just(6)), elements=st.floats(-2.5, 2.5)).map(
    lambda e: hc.DEFAULT_DESIGN * 10.0**e
)
bad_designs = st.one_of(
    wide_designs.map(lambda X: X * 1e3),
    hnp.arrays(np.float64, hnp.array_shapes(min_dims=0, max_dims=3, max_side=7), elements=floats_any),
    hnp.arrays(np.complex128, (1, 6)),
    hnp.arrays(np.int64, (2, 6)),
    hnp.arrays(np.bool_, (1, 6)),
    st.lists(scalars, min_size=6, max_size=6),
    junk,
)
vehicle_fields = ["m_c", "m_s", "I_s", "m_tf", "m_tr", "k_tf", "k_tr", "c_tf", "c_tr", "a", "b", "r"]
scaled_params = st.builds(
    lambda name, f: hc.VehicleParams().with_changes(**{name: getattr(hc.VehicleParams(), name) * f}),
    st.sampled_from(vehicle_fields),
    st.floats(0.25, 4.0),
)
speed_profiles = st.lists(
    st.tuples(st.floats(0.0, 10.0), st.floats(0.1, 100.0)), min_size=1, max_size=4, unique_by=lambda k: k[0]
).map(sorted)
bad_speed_profiles = st.one_of(
    st.lists(st.tuples(floats_any, floats_any), min_size=1, max_size=3),
    st.lists(st.tuples(st.floats(0.0, 10.0), st.floats(100.0, 1e308, exclude_min=True)), min_size=1, max_size=2),
    st.sampled_from([[], [(1.0, 20.0), (1.0, 30.0)], [(2.0, 20.0), (1.0, 30.0)], [(0.0,)], [(0.0, 20.0, 1.0)]]),
    hnp.arrays(np.float64, st.tuples(st.integers(1, 3), st.integers(1, 3)), elements=floats_any),
)
constant_speeds = st.one_of(
    st.floats(0.1, 100.0), st.sampled_from([0.1, 100.0, 24.4, np.float32(20.0), np.int64(20), 7])
)
VALID_RUN = {
    "X": st.one_of(box_designs, box_designs.map(lambda X: X[0].tolist()), wide_designs),
    "speed": st.one_of(constant_speeds, constant_speeds, speed_profiles, speed_profiles.map(hc.SpeedProfile.of)),
    "dt": st.sampled_from([1e-3, 5e-4, 2e-3, 1e-4, 4e-3, 1e-6]),
    "params": st.one_of(st.sampled_from([None, hc.VehicleParams()]), scaled_params),
    "check_bounds": st.booleans(),
}
BAD_RUN = {
    "X": bad_designs,
    "speed": st.one_of(
        scalars, st.floats(100.0, 1e308, exclude_min=True), st.floats(-1e3, 0.1, exclude_max=True), bad_speed_profiles
    ),
    "dt": st.one_of(scalars, st.floats(0.1, 1e308, exclude_min=True), st.floats(-1.0, 1e-6, exclude_max=True)),
    "params": st.one_of(scalars, st.sampled_from([{}, "x", hc.VehicleParams, {"m_c": 1.0}])),
    "check_bounds": st.one_of(st.just(False), scalars),  # any truthy value turns the check on
}
if "run_in" in inspect.signature(hc.evaluate_designs).parameters:  # (new in this version: fuzzed where it exists)
    VALID_RUN["run_in"] = st.one_of(st.just(0.0), st.floats(0.0, 30.0))
    BAD_RUN["run_in"] = st.one_of(scalars, st.floats(1e5, 1e308, exclude_min=True), st.floats(-1e3, 0.0, exclude_max=True))


@_settings(MANY)
@given(args=one_bad(VALID_RUN, BAD_RUN))
@example(args=dict(X=hc.DEFAULT_DESIGN, speed=1e-310, dt=1e-3, params=None, check_bounds=True))
@example(args=dict(X=hc.DEFAULT_DESIGN, speed=np.int64(20), dt=1e-3, params=None, check_bounds=True))
@example(args=dict(X=hc.DEFAULT_DESIGN, speed=True, dt=1e-3, params=None, check_bounds=True))
@example(args=dict(X=hc.DEFAULT_DESIGN, speed=10**400, dt=1e-3, params=None, check_bounds=True))  # was OverflowError
@example(args=dict(X=[10**400] * 6, speed=20.0, dt=1e-3, params=None, check_bounds=False))  # was OverflowError
@example(args=dict(X=hc.DEFAULT_DESIGN, speed=10**5000, dt=1e-3, params=None, check_bounds=True))  # repr() refused it
@example(args=dict(X=[10**5000] * 6, speed=20.0, dt=1e-3, params=None, check_bounds=True))
@example(
    args=dict(X=hc.DEFAULT_DESIGN, speed="x" * 100_000, dt=1e-3, params=None, check_bounds=True)
)  # a 100 kB message
@example(args=dict(X=hc.DEFAULT_DESIGN, speed=20.0, dt=1e-3, params={}, check_bounds=True))
@example(args=dict(X=hc.DEFAULT_DESIGN, speed=20.0, dt=1e-3, params="x", check_bounds=True))
@example(args=dict(X=np.zeros((0, 6)), speed=20.0, dt=1e-3, params=None, check_bounds=True))
@example(args=dict(X=hc.DEFAULT_DESIGN, speed=[(0.0, 10.0), (0.5, 30.0)], dt=1e-3, params=None, check_bounds=True))
@example(args=dict(X=hc.DEFAULT_DESIGN, speed=[(0.0, 10.0), (0.0, 30.0)], dt=1e-3, params=None, check_bounds=True))
@pytest.mark.slow
def test_evaluate_designs(args: dict[str, Any]) -> None:
    X, speed, dt, params, check_bounds = (args[k] for k in ("X", "speed", "dt", "params", "check_bounds"))
    extra = {"run_in": args["run_in"]} if "run_in" in args else {}
    ok, F = outcome(
        lambda: hc.evaluate_designs(X, ROAD, speed, dt, params, check_bounds=check_bounds, **extra), "inputs"
    )
    if ok:
        assert F.shape == (np.atleast_2d(np.asarray(X, dtype=float)).shape[0], 3)
        assert_finite(F, "objectives")
        assert (F > 0).all()


VALID_SPECTRAL = {
    **{k: VALID_RUN[k] for k in ("X", "params", "check_bounds")},
    "speed": constant_speeds,
    "road_class": st.one_of(st.sampled_from(list("ABCDEFGH") + ["c", " d "]), st.floats(1e-8, 1e-1)),
}
BAD_SPECTRAL = {
    **BAD_RUN,
    "speed": st.one_of(BAD_RUN["speed"], speed_profiles),  # a stationary response needs one speed
    "road_class": st.one_of(
        st.sampled_from(["I", "", "AB", "h"]),
        scalars,
        st.floats(10.0, 1e308, exclude_min=True),  # G_d(n0) [m^3] outside its plausible range
        st.floats(0.0, 1e-9, exclude_max=True),
    ),
}


@_settings(MANY)
@given(args=one_bad(VALID_SPECTRAL, BAD_SPECTRAL))
@example(args=dict(X=hc.DEFAULT_DESIGN, speed=1e100, params=None, check_bounds=True, road_class="C"))
@example(args=dict(X=hc.DEFAULT_DESIGN, speed=24.4, params=None, check_bounds=True, road_class=10**400))
@example(args=dict(X=hc.DEFAULT_DESIGN, speed=1.0, params=None, check_bounds=True, road_class=5e-324))  # was 0
@example(args=dict(X=hc.DEFAULT_DESIGN, speed=1.0, params=None, check_bounds=True, road_class=2.5e306))  # was inf
@example(args=dict(X=hc.DEFAULT_DESIGN, speed=10**400, params=None, check_bounds=True, road_class="C"))
@pytest.mark.slow
def test_spectral_objectives(args: dict[str, Any]) -> None:
    X, speed, params, check_bounds, road_class = (args[k] for k in ("X", "speed", "params", "check_bounds", "road_class"))
    ok, F = outcome(lambda: hc.spectral_objectives(X, road_class, speed, params, check_bounds=check_bounds), "inputs")
    if ok:
        assert_finite(F, "spectral objectives")
        assert (F > 0).all()


# ------------------------------------------------------------------ vehicle parameters

PARAM_FIELDS = [f.name for f in fields(hc.VehicleParams)]
param_changes = st.dictionaries(
    st.sampled_from(PARAM_FIELDS),
    st.one_of(
        st.floats(0.25, 4.0).map(lambda f: ("scale", f)),  # a plausible car (a flag: flipped)
        st.floats(0.25, 4.0).map(lambda f: ("scale", f)),
        st.floats(0.25, 4.0).map(lambda f: ("scale", f)),
        opaque(st.one_of(scalars, st.sampled_from([1e-300, 5e-324, 1e9, 1e12, 1e300]))).map(lambda v: ("set", v)),
    ),
    min_size=1,
    max_size=3,
)


def _scaled(value: Any, factor: float) -> Any:
    if isinstance(value, bool):
        return not value
    return value * factor if value else 0.05 * factor  # the nonlinear elements are 0 (off) by default


@_settings(FEW)
@given(changes=param_changes)
@example(changes={"m_c": ("set", 5e-324)})  # k / m overflows
@example(changes={"m_tf": ("set", 1e-300), "k_tf": ("set", 1e9)})
@example(changes={"I_s": ("set", 1e-300)})
@example(changes={"a": ("set", 10**400)})
@example(changes={"tire_liftoff": ("set", 1)})
@pytest.mark.slow
def test_vehicle_params(changes: dict[str, tuple[str, Any]]) -> None:
    """Any VehicleParams the constructor accepts simulates to finite objectives, or is a ValueError."""
    default = hc.VehicleParams()
    values = {k: v if how == "set" else _scaled(getattr(default, k), v) for k, (how, v) in changes.items()}
    ok, params = outcome(lambda: hc.VehicleParams(**values), "params")
    if not ok:
        return
    for name in PARAM_FIELDS:
        assert_finite(getattr(params, name), name)
    ok, F = outcome(lambda: hc.evaluate_designs(hc.DEFAULT_DESIGN, ROAD, 24.4, 1e-3, params), "evaluate")
    if ok:
        assert_finite(F, "objectives")
    ok, S = outcome(lambda: hc.spectral_objectives(hc.DEFAULT_DESIGN, "C", 24.4, params), "spectral")
    if ok:
        assert_finite(S, "spectral objectives")
    ok, env = outcome(lambda: HalfCarRoadEnv(params=params, **SMALL), "env")
    if ok:
        ok, res = outcome(lambda: env.reset(seed=0))
        if ok:
            assert_finite(res, "reset")
            ok, res = outcome(lambda: env.step(np.ones(2)))
            assert ok, f"a step failed: {res}"
            assert_step_finite(res)


# ------------------------------------------------------------------ roads

profiles = st.integers(2, 8).flatmap(
    lambda n: st.tuples(
        st.lists(st.floats(-1e3, 1e6), min_size=n, max_size=n, unique=True).map(sorted),
        st.lists(st.floats(-1e4, 1e4), min_size=n, max_size=n),
    )
)
bad_positions = st.one_of(st.lists(st.one_of(st.floats(-1e3, 1e3), floats_any), max_size=6), junk)
bad_heights = st.one_of(st.lists(st.one_of(st.floats(-2e4, 2e4), floats_any), max_size=6), junk)


@_settings(SOME)
@given(
    profile=st.one_of(
        profiles,
        profiles,
        st.tuples(bad_positions, bad_heights),
        profiles.flatmap(lambda p: st.tuples(st.just(p[0]), bad_heights)),
        profiles.flatmap(lambda p: st.tuples(bad_positions, st.just(p[1]))),
    )
)
@example(profile=([-1e308, 1e308], [0.0, 0.0]))  # the shift to x = 0 overflowed
@example(profile=([0.0, 1e200], [0.0, 0.0]))  # a spline over 1e200 m has NaN slopes
@example(profile=([0.0, 1e300], [0.0, 1.0]))
@example(profile=([0.0, 1e-10], [0.0, 0.0]))
@example(profile=([0.0, 1.0, 2.0], [0.0, 1e308, -1e308]))
@example(profile=([0.0, None], [0.0, 0.0]))  # was TypeError (float(None))
@example(profile=([0.0, 10**400], [0.0, 0.0]))  # was OverflowError
@example(profile=(np.array([0.0, 1.0 + 1j]), [0.0, 0.0]))  # the imaginary part was dropped
def test_road_from_samples(profile: tuple[Any, Any]) -> None:
    ok, road = outcome(lambda: hc.Road.from_samples(*profile), "samples")
    if ok:
        _check_road(road)


def _check_road(road: hc.Road) -> None:
    for name in ("x_nodes", "y_nodes", "dydx_nodes"):
        assert_finite(getattr(road, name), name)
    assert road.x_nodes[0] == 0.0 and (np.diff(road.x_nodes) > 0).all()
    assert_finite(road.height(np.linspace(-5.0, road.length + 5.0, 9)), "height")
    ok, n = outcome(lambda: road.n_samples(24.4, 1e-3))  # a road too long to sample is a ValueError
    if ok and n <= 20_000:  # a ValueError too if the road's band is too wide for dt
        ok, F = outcome(lambda: hc.evaluate_designs(hc.DEFAULT_DESIGN, road, 24.4, 1e-3))
        if ok:
            assert_finite(F, "objectives")


VALID_ROAD = {
    "classes": st.one_of(
        st.text(alphabet="ABCDEFGHabc", min_size=1, max_size=3),
        st.lists(st.sampled_from("ABC"), min_size=1, max_size=2),
    ),
    "length": st.one_of(st.floats(0.5, 30.0), st.lists(st.floats(0.5, 20.0), min_size=1, max_size=1)),
    "seed": st.one_of(st.integers(0, 2**64), st.none(), st.just(np.random.default_rng(3))),
    "band": st.one_of(st.just(hc.DEFAULT_BAND), st.tuples(st.floats(1e-3, 0.5), st.floats(0.6, 5.0))),
}
BAD_ROAD = {
    "classes": st.one_of(st.sampled_from(["", "I", "AZ", ["A", 1]]), junk),
    "length": st.one_of(st.sampled_from([1e9, 1e308, 1e-310, 0.01, -1.0, 10**400, [20.0] * 5]), junk),
    "seed": st.one_of(st.integers(max_value=-1), floats_any, st.booleans(), st.text(max_size=2)),
    "band": st.one_of(
        st.tuples(floats_any, floats_any),
        st.tuples(st.floats(0.1, 3.0), st.floats(3.0, 1e308)),
        st.sampled_from([(2.0, 1.0), (0.0, 1.0), (1.0,), (1, 2, 3)]),
        junk,
    ),
}


@_settings(FEW)
@given(args=one_bad(VALID_ROAD, BAD_ROAD))
@example(args=dict(classes="C", length=20.0, seed=0, band=(0.011, 1e12)))  # was MemoryError: harmonics allocated first
@example(args=dict(classes="C", length=20.0, seed=0, band=(1e-300, 1e308)))  # was OverflowError: ceil(inf)
@example(args=dict(classes="C", length=20.0, seed=0, band=(0.011, 10**400)))  # was OverflowError: float(int)
@example(args=dict(classes=[10**5000], length=20.0, seed=0, band=(0.011, 2.83)))  # repr() refused the int
@example(args=dict(classes="C", length=10**5000, seed=0, band=(0.011, 2.83)))
@example(args=dict(classes="C", length=1e5, seed=0, band=(0.011, 1e3)))
def test_road_iso8608(args: dict[str, Any]) -> None:
    set_memory_budget(100_000_000)  # a wide band is legitimate but big: keep the test fast
    try:
        ok, road = outcome(
            lambda: hc.Road.iso8608(args["classes"], args["length"], seed=args["seed"], band=args["band"]), "road"
        )
    finally:
        set_memory_budget(None)
    if ok:
        _check_road(road)


# ------------------------------------------------------------------ CSV files

HUGE_FIELD = "1" * 140_000
cell = st.one_of(
    st.floats(-1e4, 1e4).map(repr),
    st.floats(-1e4, 1e4).map(repr),
    floats_any.map(repr),
    st.integers().map(str),
    st.sampled_from(
        [
            "9" * 400,
            "1e999",
            "-1e308",
            "nan",
            "NaN",
            "inf",
            "distance [m]",
            "height [m]",
            "",
            " ",
            '"1"',
            '"',
            "1,5",
            "0x10",
            "1_000",
            "١٢",
            HUGE_FIELD[:200],
        ]
    ),
    st.text(max_size=6),
)
row = st.lists(cell, min_size=0, max_size=3).map(",".join)
csv_text = st.one_of(
    st.lists(row, max_size=6).map("\n".join),
    st.lists(st.tuples(st.floats(0, 100), st.floats(-1, 1)), min_size=2, max_size=6).map(
        lambda rows: "\n".join(f"{x!r},{y!r}" for x, y in sorted(rows))
    ),
    st.lists(st.tuples(st.floats(0, 100), st.floats(-1, 1)), min_size=2, max_size=6).map(
        lambda rows: "distance [m],height [m]\n" + "\n".join(f"{x!r},{y!r}" for x, y in rows)
    ),  # unsorted distances
    st.lists(st.tuples(st.floats(0, 100), st.floats(-1, 1)), min_size=2, max_size=6).map(
        lambda rows: "\n".join(f"{x!r},{y!r}" for x, y in sorted(rows))
    ),
)
csv_bytes = st.one_of(
    csv_text.map(lambda t: t.encode("utf-8")),
    csv_text.map(lambda t: t.encode("utf-8")),
    st.binary(max_size=60),
    st.tuples(csv_text, st.binary(min_size=1, max_size=4), csv_text).map(
        lambda p: p[0].encode() + p[1] + p[2].encode()
    ),
    st.sampled_from(
        [
            b"",
            b"\xef\xbb\xbf0,0\n1,1\n",
            b"0,0\r\n1,1\r\n",
            b"0,0\n\n\n1,1\n",
            b"0\x00,0\n1,1\n",
            f"0,0\n1,{HUGE_FIELD}\n".encode(),
            b"0,0\n1,1e308\n2,-1e308\n",
            b"\xff\xfe0,0\n1,1\n",
            b"1e10,0\n1e10,0\n1e10,1\n",
            b"0,0\n1e200,0\n",
        ]
    ),
)


@_settings(MANY)
@given(data=csv_bytes)
@example(data=b"0,0\n1e200,0\n")  # read fine, but the spline's error did not name the file
@example(data=b"1e10,0\n1e10,0\n1e10,1\n")  # 1e10 + 1e-9 rounds to 1e10: equal distances passed the line check
@example(data=b"0,0\n1,1e308\n2,-1e308\n")
@example(data=f"0,0\n1,{HUGE_FIELD}\n".encode())
@example(data=b"0,0\n\xff,1\n")
def test_road_from_csv(csv_dir: Path, data: bytes) -> None:
    fd, name = tempfile.mkstemp(dir=csv_dir, suffix=".csv")
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    try:
        ok, res = outcome(lambda: hc.Road.from_csv(name), "csv")
    finally:
        os.unlink(name)
    if ok:
        _check_road(res)
    else:
        assert name in str(res), f"the error must name the file: {res}"


def _last_line(cell: bytes) -> bytes:
    return b"1e4," + cell.replace(b"\n", b"").replace(b"\r", b"") + b"0"


def _is_utf8(b: bytes) -> bool:
    try:
        b.decode("utf-8")
    except UnicodeDecodeError:
        return False
    return True


@_settings(FEW)
@given(
    rows=st.lists(st.tuples(st.floats(0, 1e3), st.floats(-1, 1)), max_size=40, unique_by=lambda r: r[0]),
    last=st.binary(min_size=1, max_size=3).map(_last_line).filter(lambda b: not _is_utf8(b)),
    header=st.booleans(),
)
@example(rows=[(0.0, 0.0), (1.0, 0.0)], last=b"1e4,\xff0", header=True)  # was "line 1": decoding runs ahead of the rows
def test_non_utf8_csv_names_its_line(csv_dir: Path, rows: list[tuple[float, float]], last: bytes, header: bool) -> None:
    lines = [f"{x!r},{y!r}".encode() for x, y in sorted(rows)]
    if header:
        lines.insert(0, b"distance [m],height [m]")
    lines.append(last)
    path = csv_dir / "bad-bytes.csv"
    path.write_bytes(b"\n".join(lines) + b"\n")
    ok, exc = outcome(lambda: hc.Road.from_csv(path))
    assert not ok and f"{path} line {len(lines)}: not UTF-8" in str(exc), exc


def test_reading_csv_roads_round_trips(csv_dir: Path) -> None:
    """Not only errors: a written road reads back to the same nodes."""
    path = csv_dir / "road.csv"
    ROAD.to_csv(path, n_points=50)
    road = hc.Road.from_csv(path)
    np.testing.assert_allclose(road.x_nodes, np.linspace(0.0, ROAD.length, 50))
    assert math.isclose(road.length, ROAD.length)


