"""Property-based tests of the CLIs (study, leaderboard, train).

See property_support for the property (finite numbers or a ValueError, nothing else).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import pytest
from hypothesis import event, example, given
from hypothesis import strategies as st
from property_support import (
    OPTIONS,
    PLAUSIBLE,
    _settings,
    assert_finite,
    assert_step_finite,
    opaque,
)

from halfcar_env.envs.config import scenario_options

# ------------------------------------------------------------------ CLIs (study, leaderboard, train)
#
# The property for a CLI: exit 0 with complete, finite outputs, or a non-zero exit with one line
# on stderr and nothing written (the --out directory is not even created). Valid values are kept
# small (a study of <= 10 x 3 on <= 90 m) so that accepted runs take well under a second; bad
# values are the texts a typo or a script produces. Argument values that are valid but huge
# (--generations 10**400) are legitimate, just long, and not drawn.

FLOAT_TEXT_BAD = ["", " ", "nan", "NaN", "inf", "-inf", "1e-310", "5e-324", "1e308", "1e999", "-1", "0", "x",
                  "0x10", "1,5", "1e", "--", "9" * 400, "1" * 5000]  # fmt: skip
INT_TEXT_BAD = ["", " ", "0", "-1", "1.5", "1e3", "x", "nan", "0x10", "9" * 5000, "--"]
no_digits = st.text(st.characters(blacklist_categories=("Nd", "Cs"), blacklist_characters="\x00"), max_size=4)
STUDY_VALID = {
    "--pop-size": st.integers(4, 10).map(str),
    "--generations": st.integers(1, 3).map(str),
    "--seed": st.integers(0, 2**63 - 1).map(str),
    "--segment-length": st.floats(5.0, 30.0).map(repr),
    "--speed": st.floats(5.0, 100.0).map(repr),
    "--dt": st.sampled_from(["0.001", "5e-4", "0.002"]),
    "--road-classes": st.text(alphabet="ABCDEFGHabc", min_size=1, max_size=3),
    "--road-seed": st.integers(0, 2**32).map(str),
    "--checkpoint-every": st.integers(1, 5).map(str),
    "--hv-helper": st.sampled_from(["off", "auto"]),
}
STUDY_BAD = {
    "--pop-size": st.one_of(st.sampled_from([*INT_TEXT_BAD, "1", "9" * 400, "1000000000"]), no_digits),
    "--generations": st.one_of(st.sampled_from(INT_TEXT_BAD), no_digits),
    "--seed": st.one_of(st.sampled_from([*INT_TEXT_BAD, "9" * 30, str(2**63)]), no_digits),
    "--segment-length": st.one_of(st.sampled_from([*FLOAT_TEXT_BAD, "1e9", "0.01"]), no_digits),
    "--speed": st.one_of(st.sampled_from([*FLOAT_TEXT_BAD, "100.0001", "0.0999"]), no_digits),
    "--dt": st.one_of(st.sampled_from([*FLOAT_TEXT_BAD, "0.1", "1e-7"]), no_digits),
    "--road-classes": st.one_of(st.sampled_from(["", "Z", "AZ", "1", "   ", "Ä", "A-B"]), no_digits),
    "--road-seed": st.one_of(st.sampled_from([*INT_TEXT_BAD, "9" * 30]), no_digits),
    "--checkpoint-every": st.one_of(st.sampled_from(INT_TEXT_BAD), no_digits),
    "--hv-helper": st.one_of(st.sampled_from(["", "yes", "ON"]), no_digits),
}


def cli_args(valid: dict[str, st.SearchStrategy[str]], bad: dict[str, st.SearchStrategy[str]]) -> Any:
    """(valid, wrong) argv strategies: a few options with valid values; the same with one bad
    value or an unknown option."""
    chosen = st.fixed_dictionaries({}, optional=valid)
    one_wrong = st.tuples(chosen, st.sampled_from(sorted(bad)).flatmap(lambda k: st.tuples(st.just(k), bad[k]))).map(
        lambda p: {**p[0], p[1][0]: p[1][1]}
    )
    flat = lambda d: [x for kv in d.items() for x in kv]  # noqa: E731
    unknown = chosen.map(lambda d: [*flat(d), "--wheels", "4"])
    return chosen.map(flat), st.one_of(opaque(one_wrong.map(flat)), opaque(one_wrong.map(flat)), opaque(unknown))


def at_most_one_bad(*parts: tuple[Any, Any]) -> Any:
    """Tuples of one value per (valid, bad) strategy pair: half all valid, half with one part bad."""
    valid = st.tuples(*(v for v, _ in parts))
    one = [st.tuples(*(b if i == j else v for j, (v, b) in enumerate(parts))) for i in range(len(parts))]
    return st.one_of(opaque(valid), opaque(st.one_of(*one)))


@pytest.fixture(scope="module")
def cli_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("cli")


def _run_cli(main: Callable[[list[str]], int], argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse
            code = exc.code if isinstance(exc.code, int) else 1
    return code, err.getvalue()


def _refused_cleanly(code: int, err: str, out: Path, label: str) -> None:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    event(f"{label}: exit {code}")
    assert code in (1, 2), (code, err[-2000:])
    assert len(lines) == 1 and "error" in lines[0] and len(lines[0]) < 12_000, err[-2000:]
    assert "Traceback" not in err
    assert not out.exists(), f"a refused run left {sorted(p.name for p in out.iterdir())}"


def _finite_csv(path: Path) -> int:
    rows = path.read_text().splitlines()[1:]
    values = [float(v) for r in rows for v in r.split(",") if v]
    assert all(map(math.isfinite, values)), path
    return len(rows)


@_settings(24)
@given(argv=at_most_one_bad(cli_args(STUDY_VALID, STUDY_BAD)).map(lambda t: t[0]))
@example(argv=["--speed", "1e-310"])
@example(argv=["--dt", "1e-310"])
@example(argv=["--segment-length", "1e9"])
@example(argv=["--pop-size", "1000000000"])
@example(argv=["--pop-size", "9" * 5000])  # int() refuses over 4300 digits: still one line
@pytest.mark.slow
def test_study_cli(cli_dir: Path, argv: list[str]) -> None:
    from nsga2_study.run import main

    out = Path(tempfile.mkdtemp(dir=cli_dir)) / "study"
    base = ["run", "--out", str(out), "--pop-size", "8", "--generations", "2", "--segment-length", "20"]
    code, err = _run_cli(main, [*base, *argv, "--no-figures", "--quiet"])
    if code == 0:
        event("study: exit 0")
        result = json.loads((out / "result.json").read_text())
        assert _finite_csv(out / "front.csv") == result["front_size"] > 0
        _finite_csv(out / "hypervolume.csv")
    else:
        _refused_cleanly(code, err, out, "study")


def _yaml_value(value: Any) -> str:
    import yaml

    def plain(v: Any) -> Any:
        if isinstance(v, (tuple, list)):
            return [plain(x) for x in v]
        if isinstance(v, dict):
            return {k: plain(x) for k, x in v.items()}
        return v

    return yaml.safe_dump(plain(value), default_flow_style=True, width=10**6).strip().removesuffix("...").strip()


# plausible values a short run can afford (a suite, a training run: <= 120 m at >= 5 m/s)
SHORT = {
    **PLAUSIBLE,
    "segment_length": st.floats(5.0, 40.0),
    "speed": st.floats(5.0, 100.0),
    "speed_profile": st.lists(
        st.tuples(st.floats(0.0, 10.0), st.floats(5.0, 100.0)), min_size=1, max_size=3, unique_by=lambda k: k[0]
    ).map(sorted),
    "dt": st.sampled_from([1e-3, 5e-4, 2e-3]),
    "road_bank": st.sampled_from([0, 2]),
    "control_dt": st.sampled_from([0.01, 0.02]),
    "preview_points": st.integers(1, 50),
    "actuator_delay": st.integers(0, 50),
    "road_classes": st.text(alphabet="ABCDabc", min_size=1, max_size=3),
    "params": st.sampled_from([{"m_s": 2200.0}, {"tire_liftoff": True}]),
    "passive_design": PLAUSIBLE["passive_design"],
}
YAML_BAD = [".nan", ".inf", "-.inf", "-1", "0", "1e999", "[1, [2]]", "{a: 1}", "null", "yes", "'x'", "2020-01-01",
            "!!binary aGVsbG8=", "9" * 400, "&a [*a]", "*undefined", "[", "{", "!!python/name:os.system", "''"]  # fmt: skip
yaml_bad = st.one_of(st.sampled_from(YAML_BAD), no_digits)


def _option_items(keys: list[str]) -> Any:
    """(valid, wrong) {key: YAML text} strategies: plausible values of some of ``keys``; the same
    with one bad value (or an unknown key)."""
    valid = {k: SHORT[k].map(_yaml_value) for k in keys if k in SHORT}
    chosen = st.fixed_dictionaries({}, optional=valid).map(
        lambda d: {k: v for k, v in d.items() if k != "speed" or "speed_profile" not in d}  # one of them
    )
    wrong = st.tuples(chosen, st.sampled_from([*sorted(valid), "junk"]), yaml_bad).map(
        lambda p: {**p[0], p[1]: p[2]}
    )
    return chosen, wrong


SEEDS_VALID = ["seeds: {public: [0, 1]}", "seeds: {public: [0], held_out: [5]}"]
SEEDS_BAD = ["seeds: {public: [-1]}", "seeds: {public: []}", "seeds: {public: [x]}", "seeds: {public: [1.5]}",
             "seeds: {public: [99999999999999999999]}", "seeds: [0, 1]", ""]  # fmt: skip
POLICIES_VALID = ["skyhook", "passive", "skyhook,passive"]
POLICIES_BAD = ["nope", "", "skyhook,", "ppo:/nonexistent", "skyhook,skyhook", "passive:x"]


@_settings(40)
@given(
    case=at_most_one_bad(
        _option_items(sorted(scenario_options() & set(SHORT))),
        (st.sampled_from(SEEDS_VALID), st.sampled_from(SEEDS_BAD)),
        (st.sampled_from(POLICIES_VALID), st.sampled_from(POLICIES_BAD)),
    )
)
@example(case=({"actuator_delay": "-3"}, "seeds: {public: [0]}", "skyhook"))
@example(case=({"speed": ".nan"}, "seeds: {public: [0]}", "skyhook"))
@example(case=({"junk": "1"}, "seeds: {public: [0]}", "skyhook"))
@example(case=({"actuator": "*undefined"}, "seeds: {public: [0]}", "skyhook"))  # was a 3-line YAML error
def test_leaderboard_cli(cli_dir: Path, case: tuple[dict[str, str], str, str]) -> None:
    items, top, policies = case
    from baselines.leaderboard import main

    root = Path(tempfile.mkdtemp(dir=cli_dir))
    base = {"name": "s", "road_classes": "C"}
    if "speed_profile" not in items:
        base["speed"] = "20.0"  # (a scenario has a speed or a speed profile)
    scenario = ", ".join(f"{k}: {v}" for k, v in {**base, **items}.items())
    suite = root / "suite.yaml"
    suite.write_text(f"suite: fuzz\nversion: 1\ndefaults: {{segment_length: 30.0}}\nscenarios:\n  - {{{scenario}}}\n{top}\n")
    out = root / "lb"
    code, err = _run_cli(main, ["--suite", str(suite), "--policies", policies, "--out", str(out), "--no-plots",
                                "--no-progress"])  # fmt: skip
    if code == 0:
        event("leaderboard: exit 0")
        board = json.loads((out / "leaderboard.json").read_text())
        assert_finite(board, "leaderboard.json")
        assert (out / "leaderboard.md").is_file() and (out / "leaderboard.csv").is_file()
    else:
        _refused_cleanly(code, err, out, "leaderboard")


TRAIN_VALID = {
    "--n-envs": st.integers(1, 3).map(str),
    "--seed": st.integers(0, 2**63 - 1).map(str),
    "--timesteps": st.integers(1, 10**6).map(str),
    "--verbose": st.sampled_from(["0", "1"]),
}
TRAIN_BAD = {
    "--n-envs": st.one_of(st.sampled_from([*INT_TEXT_BAD, "9" * 400, "100000"]), no_digits),
    "--seed": st.one_of(st.sampled_from([*INT_TEXT_BAD, "9" * 30]), no_digits),
    "--timesteps": st.one_of(st.sampled_from([*INT_TEXT_BAD, "1e5", "9" * 400]), no_digits),
    "--verbose": st.one_of(st.sampled_from(["3", "-1", "x"]), no_digits),
    "--hyperparams": st.sampled_from(["/nonexistent.yml", "", "."]),
}


def _stub_training(cfg: Any, out: Path, **_: Any) -> dict[str, bytes]:
    """Instead of training: the env the run would train on, a reset and two finite steps."""
    env = gym.make("HalfCarRoad-v0", **dict(cfg.env_kwargs))
    assert_finite(env.reset(seed=cfg.seed % 2**32), "reset")
    for _i in range(2):
        assert_step_finite(env.step(env.action_space.sample()))
    env.close()
    return {"model.zip": b"stub", "config.json": b"{}\n"}


@_settings(60)
@given(
    case=at_most_one_bad(
        cli_args(TRAIN_VALID, TRAIN_BAD),
        _option_items(sorted(set(OPTIONS) & set(SHORT))),
        (st.sampled_from(["ppo", "sac", "td3"]), st.sampled_from(["a2c", "", "PPO"])),
    )
)
@example(case=(["--n-envs", "0"], {}, "ppo"))
@example(case=(["--seed", "-1"], {}, "ppo"))
@example(case=([], {"speed": "-1"}, "ppo"))
@example(case=([], {"wheels": "4"}, "ppo"))
@example(case=(["--hyperparams", "/nonexistent.yml"], {}, "sac"))
def test_train_cli(cli_dir: Path, case: tuple[list[str], dict[str, str], str]) -> None:
    """Everything up to the training itself (replaced by a stub that checks the env it gets)."""
    argv, env_items, algo = case
    from unittest import mock

    from baselines import train

    out = Path(tempfile.mkdtemp(dir=cli_dir)) / "run"
    kwargs = [f"{k}={v}" for k, v in env_items.items()]
    full = ["--algo", algo, "--out", str(out), "--no-progress", *argv, *(["--env-kwargs", *kwargs] if kwargs else [])]
    with mock.patch.object(train, "_train_files", _stub_training):
        code, err = _run_cli(train.main, full)
    if code == 0:
        event("train: exit 0")
        assert (out / "model.zip").read_bytes() == b"stub"
    else:
        _refused_cleanly(code, err, out, "train")
