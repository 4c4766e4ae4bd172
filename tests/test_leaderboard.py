"""Leaderboard CLI: outputs, determinism, Dask, suites, and bad input leaving no files."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

import halfcar_env
from baselines.leaderboard import OUTPUT_FILES, main
from baselines.suites import SuiteError, load_suite


def _run(args: list[str], capsys) -> tuple[int, str]:
    code = main([*args, "--no-progress"])
    return code, capsys.readouterr().err


def _no_outputs(out: Path) -> bool:
    return not out.exists() or not any(out.iterdir())


@pytest.mark.slow
def test_quick_suite_outputs(tmp_path: Path, capsys) -> None:
    out = tmp_path / "lb"
    code, err = _run(["--suite", "quick", "--policies", "passive,skyhook,groundhook,hybrid,lqr", "--out", str(out)],
                     capsys)  # fmt: skip
    assert code == 0, err
    for name in OUTPUT_FILES:
        assert (out / name).stat().st_size > 0, name
    rows = list(csv.DictReader((out / "leaderboard.csv").open()))
    assert [r["policy"] for r in rows] == ["passive", "skyhook", "groundhook", "hybrid", "lqr"]
    for r in rows:
        assert float(r["seat_acc_rms"]) > 0 and math.isfinite(float(r["score"]))
        assert int(r["n_episodes"]) == 9
    assert float(rows[0]["score"]) == 1.0
    for r in rows:  # tuned, no classical controller is worse than the passive car
        assert float(r["score"]) <= 1.0 + 1e-12, r["policy"]
        assert 0.0 <= float(r["chatter"]) < 1.5 and float(r["force_rms"]) >= 0.0
    imp = list(csv.DictReader((out / "improvement.csv").open()))
    assert len(imp) == 5 * 4  # every ordered pair
    p = {(r["policy"], r["other"]): float(r["p_improvement"]) for r in imp}
    assert p[("lqr", "passive")] == 1.0 and p[("passive", "lqr")] == 0.0
    assert all(abs(p[(a, b)] + p[(b, a)] - 1.0) < 1e-3 for a, b in p)  # P(X<Y) + P(Y<X) = 1 without ties
    doc = json.loads((out / "leaderboard.json").read_text())
    assert doc["suite"] == "quick" and doc["suite_version"] == load_suite("quick").version
    assert doc["package_version"] == halfcar_env.__version__
    assert len(doc["episodes"]) == 5 * 9
    md = (out / "leaderboard.md").read_text()
    assert "lqr (privileged)" in md and "| skyhook |" in md
    assert (out / "scores.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_leaderboard_is_deterministic(tmp_path: Path, tiny_suite: Path, capsys) -> None:
    outs = [tmp_path / "a", tmp_path / "b"]
    for out in outs:
        code, err = _run(["--suite", str(tiny_suite), "--policies", "skyhook,hybrid-onoff,lqr", "--out", str(out)],
                         capsys)  # fmt: skip
        assert code == 0, err
    for name in OUTPUT_FILES:
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name


def test_held_out_reported_separately(tmp_path: Path, tiny_suite: Path, capsys) -> None:
    out = tmp_path / "lb"
    assert _run(["--suite", str(tiny_suite), "--policies", "skyhook", "--out", str(out), "--no-plots"], capsys)[0] == 0
    doc = json.loads((out / "leaderboard.json").read_text())
    assert set(doc["splits"]) == {"public", "held_out"}
    assert {e["seed"] for e in doc["episodes"] if e["split"] == "held_out"} == {7}
    row = next(csv.DictReader((out / "leaderboard.csv").open()))
    assert row["held_out_n_episodes"] == "1"
    assert "Held-out seeds" in (out / "leaderboard.md").read_text()


@pytest.mark.slow
def test_dask_matches_in_process(tmp_path: Path, tiny_suite: Path, capsys) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    args = ["--suite", str(tiny_suite), "--policies", "skyhook,lqr", "--no-plots", "--chunk", "1"]
    assert _run([*args, "--out", str(a)], capsys)[0] == 0
    code, err = _run([*args, "--out", str(b), "--workers", "2"], capsys)
    assert code == 0, err
    for name in ("leaderboard.csv", "leaderboard.json", "leaderboard.md"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_ci_is_stratified_by_scenario(tmp_path: Path, capsys) -> None:
    """The score CI is the stratified bootstrap (scenarios are strata) of the per-episode scores."""
    out = tmp_path / "lb"
    assert _run(["--suite", "quick", "--policies", "skyhook", "--out", str(out), "--no-plots", "--split", "public"],
                capsys)[0] == 0  # fmt: skip
    doc = json.loads((out / "leaderboard.json").read_text())
    ref = {(e["scenario"], e["seed"]): e["metrics"] for e in doc["episodes"] if e["policy"] == "passive"}
    eps = [e for e in doc["episodes"] if e["policy"] == "skyhook"]
    from baselines.report import paper_ratio
    from baselines.stats import stratified_ci

    x = [paper_ratio(e["metrics"], ref[(e["scenario"], e["seed"])]) for e in eps]
    row = next(r for r in doc["splits"]["public"] if r["policy"] == "skyhook")["scores"]["score"]
    assert (row["iqm"], row["ci_low"], row["ci_high"]) == stratified_ci(x, [e["scenario"] for e in eps])
    assert row["ci_low"] < row["iqm"] < row["ci_high"]


# ---------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("policies", "message"),
    [
        ("passive,skyhok", "unknown policy 'skyhok'"),
        ("ppo:{tmp}/missing", "does not exist"),
        ("ppo:{tmp}/corrupt.zip", "cannot load model"),
        ("ppo", "needs a path"),
        ("skyhook,skyhook", "listed twice"),
        ("nsga2-knee:{tmp}/nostudy", "no NSGA-II extremes"),
    ],
)
def test_bad_policy_gives_clear_error_and_no_files(tmp_path: Path, capsys, policies: str, message: str) -> None:
    (tmp_path / "corrupt.zip").write_bytes(b"PK\x03\x04 this is not a model")
    out = tmp_path / "lb"
    code, err = _run(["--suite", "quick", "--policies", policies.format(tmp=tmp_path), "--out", str(out)], capsys)
    assert code == 2
    assert message in err and err.startswith("error:")
    assert _no_outputs(out)


MALFORMED = {
    "yaml": ("suite: x\nversion: 1\nscenarios: [\n", "not valid YAML"),
    "missing": ("suite: x\nversion: 1\nseeds: {public: [0]}\n", "missing required key 'scenarios'"),
    "class": ("suite: x\nversion: 1\nscenarios: [{name: a, road_classes: Z, speed: 20, segment_length: 10}]\n"
              "seeds: {public: [0]}\n", "road_classes must be a non-empty string of ISO 8608 classes"),
    "speed": ("suite: x\nversion: 1\nscenarios: [{name: a, road_classes: C, speed: -3, segment_length: 10}]\n"
              "seeds: {public: [0]}\n", "speed must be a finite number in [0.1, 100] m/s"),
    "key": ("suite: x\nversion: 1\nscenarios: [{name: a, road_classes: C, speed: 3, segment_length: 10, wheels: 3}]\n"
            "seeds: {public: [0]}\n", "unknown key"),
    "seeds": ("suite: x\nversion: 1\nscenarios: [{name: a, road_classes: C, speed: 3, segment_length: 10}]\n"
              "seeds: {public: [0], held_out: [0]}\n", "overlap"),
    "version": ("suite: x\nversion: one\nscenarios: []\nseeds: {public: [0]}\n", "'version' must be an int"),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_suite_gives_clear_error_and_no_files(tmp_path: Path, capsys, case: str) -> None:
    text, message = MALFORMED[case]
    suite = tmp_path / "bad.yaml"
    suite.write_text(text)
    out = tmp_path / "lb"
    code, err = _run(["--suite", str(suite), "--out", str(out)], capsys)
    assert code == 2
    assert message in err and str(suite) in err
    assert _no_outputs(out)


def test_unknown_suite(tmp_path: Path, capsys) -> None:
    out = tmp_path / "lb"
    code, err = _run(["--suite", "quik", "--out", str(out)], capsys)
    assert code == 2 and "unknown suite 'quik'" in err and "quick" in err
    assert _no_outputs(out)
    with pytest.raises(SuiteError, match="cannot read"):
        load_suite(tmp_path / "absent.yaml")


@pytest.mark.slow
def test_failure_while_running_leaves_previous_files(tmp_path: Path, tiny_suite: Path, capsys, monkeypatch) -> None:
    """An error mid-run writes nothing: an earlier leaderboard in DIR stays intact."""
    out = tmp_path / "lb"
    assert _run(["--suite", str(tiny_suite), "--policies", "skyhook", "--out", str(out)], capsys)[0] == 0
    before = _files(out)

    from baselines import evaluate

    def boom(*args, **kwargs):
        raise FloatingPointError("simulated blow-up")

    monkeypatch.setattr(evaluate, "run_episode", boom)
    code, err = _run(["--suite", str(tiny_suite), "--policies", "lqr", "--out", str(out), "--overwrite"], capsys)
    assert code == 1 and "simulated blow-up" in err and "no files written" in err
    assert _files(out) == before


def _files(out: Path) -> dict[str, bytes]:
    """The leaderboard's files (not the hidden lock file, whose content names the last holder)."""
    return {p.name: p.read_bytes() for p in out.iterdir() if not p.name.startswith(".")}


def test_existing_leaderboard_needs_overwrite(tmp_path: Path, tiny_suite: Path, capsys) -> None:
    out = tmp_path / "lb"
    assert _run(["--suite", str(tiny_suite), "--policies", "skyhook", "--out", str(out), "--no-plots"], capsys)[0] == 0
    before = _files(out)
    code, err = _run(["--suite", str(tiny_suite), "--policies", "lqr", "--out", str(out), "--no-plots"], capsys)
    assert code == 2 and "already holds a leaderboard" in err and "--overwrite" in err
    assert _files(out) == before
    code, err = _run(["--suite", str(tiny_suite), "--policies", "lqr", "--out", str(out), "--no-plots", "--overwrite"],
                     capsys)  # fmt: skip
    assert code == 0, err
    assert _files(out)["leaderboard.csv"] != before["leaderboard.csv"]


def test_out_must_be_a_directory(tmp_path: Path, capsys) -> None:
    f = tmp_path / "file"
    f.write_text("x")
    code, err = _run(["--suite", "quick", "--out", str(f)], capsys)
    assert code == 2 and "not a directory" in err


def test_nsga2_passive_design_is_scored(tmp_path: Path, tiny_suite: Path, capsys) -> None:
    """A study's knee design drives as a passive car with that design (env override)."""
    study = tmp_path / "study"
    study.mkdir()
    head = "point,role,k_s [N/m],c_s [N s/m],k_f [N/m],c_f [N s/m],k_r [N/m],c_r [N s/m],f1 [m/s^2],f2 [m],f3 [m]"
    x = ",".join(map(str, halfcar_env.PAPER_DESIGNS["A"]))
    (study / "extremes.csv").write_text(f"{head}\nA,min-f1,{x},0.02,0.001,0.001\nK,knee,{x},0.02,0.001,0.001\n")
    out = tmp_path / "lb"
    code, err = _run(["--suite", str(tiny_suite), "--policies", f"nsga2-knee:{study}", "--out", str(out), "--no-plots"],
                     capsys)  # fmt: skip
    assert code == 0, err
    rows = {r["policy"]: r for r in csv.DictReader((out / "leaderboard.csv").open())}
    knee = rows[f"nsga2-knee:{study}"]
    assert float(knee["actuator_power_mean"]) == 0.0  # passive: no actuator work
    assert abs(float(knee["score"]) - 1.0) > 0.05  # another car than the reference
