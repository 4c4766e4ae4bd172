"""baselines.pareto: the passive path reproduces the study, the LQR sweep front, bad input."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import halfcar_env as hc
from baselines.controllers import ControlContext, Passive, Skyhook
from baselines.pareto import (
    OUTPUT_FILES,
    PASSIVE_TOLERANCE,
    evaluate_policy,
    hypervolume,
    load_study,
    main,
    non_dominated,
    run_pareto,
    sweep_weightings,
)
from nsga2_study.problem import StudySettings
from nsga2_study.run import RunOptions, run_study

PPO = Path(__file__).resolve().parents[1] / "results" / "standard" / "models" / "ppo-seed0"
# a short road (1 230 samples) and a tiny population keep every study below a second
TINY = {"pop_size": 8, "generations": 3, "road_classes": "AB", "segment_length": 15.0}


def _study(root: Path, **kw: float) -> Path:
    out = root / "study"
    run_study(StudySettings(**{**TINY, **kw}), out, RunOptions(quiet=True, figures=False))
    return out


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _study(tmp_path_factory.mktemp("pareto"))


@pytest.fixture(scope="module")
def study(study_dir: Path):  # noqa: ANN201
    return load_study(study_dir)


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(np.asarray(a) / np.asarray(b) - 1.0)))


def test_passive_centre_reproduces_evaluate_designs(study) -> None:  # noqa: ANN001
    s = study.settings
    ref = hc.evaluate_designs(np.array(hc.DEFAULT_DESIGN)[None], study.road, s.speed, s.dt)[0]
    res = evaluate_policy(Passive(), study)
    assert res.samples == study.road.n_samples(s.speed, s.dt)
    assert _rel(res.f, ref) < PASSIVE_TOLERANCE
    assert _rel(res.f, study.scale) < PASSIVE_TOLERANCE  # the study's HV units are those numbers
    assert res.power == 0.0


def test_passive_front_designs_reproduce_front_csv(study) -> None:  # noqa: ANN001
    """Designs of front.csv under a zero-force actuator give front.csv's f1-f3 (and the knee's)."""
    for i in (0, len(study.front_X) - 1):
        res = evaluate_policy(Passive(study.front_X[i]), study)
        assert _rel(res.f, study.front_F[i]) < PASSIVE_TOLERANCE
    k = int(np.flatnonzero((study.front_X == study.knee).all(axis=1))[0])
    assert _rel(evaluate_policy(Passive(study.knee), study, control_dt=0.005).f, study.front_F[k]) < PASSIVE_TOLERANCE


def test_held_actions_are_the_env_at_the_control_interval(study) -> None:  # noqa: ANN001
    """One Newmark step per env step with the action held m steps = the env at control_dt = m dt, bit for bit."""
    s = study.settings
    common = {"road_seed": s.road_seed, "speed": s.speed, "dt": s.dt, "road_precision": "float64"}
    fine = gym.make(hc.ENV_ID, control_dt=s.dt, **common)
    coarse = gym.make(hc.ENV_ID, control_dt=10 * s.dt, **common)
    ctrl = Skyhook(c_sky=2000.0)
    obs_c, info_c = coarse.reset(options={"road": study.road})
    obs_f, info_f = fine.reset(options={"road": study.road})
    ctrl.reset(ControlContext.from_env(coarse))
    for _ in range(50):
        a = np.asarray(ctrl.act(obs_c, info_c), dtype=np.float64)
        for _ in range(10):
            obs_f, *_, info_f = fine.step(a)
        obs_c, *_, info_c = coarse.step(a)
        np.testing.assert_array_equal(info_f["state"], info_c["state"])
        np.testing.assert_array_equal(obs_f, obs_c)


def test_default_road_precision_is_float32() -> None:
    env = gym.make(hc.ENV_ID)
    env.reset(seed=0)
    assert env.unwrapped._batch.shared.dtype == np.float32


@pytest.mark.slow
def test_sweep_weightings_spread_and_validate() -> None:
    ws = sweep_weightings(7)
    assert len(ws) == 7 and len({w.as_tuple() for w in ws}) == 7
    assert {int(np.argmax(w.as_tuple())) for w in ws} == {0, 1, 2}
    for bad in (2, 501, 3.5):
        with pytest.raises(ValueError):
            sweep_weightings(bad)  # type: ignore[arg-type]


def test_lqr_sweep_front_is_non_dominated_and_covers_the_extremes(study) -> None:  # noqa: ANN001
    res = run_pareto(study, [Passive()], lqr_sweep=6, sweep_designs=("centre",))
    assert res.passive_check < PASSIVE_TOLERANCE
    sweep = [p for p in res.points if p.kind == "sweep"]
    assert len(sweep) == 6
    F = np.array([res.points[i].f for i in res.active_front])
    for i, f in enumerate(F):  # no member of the active front dominates another
        others = np.delete(F, i, axis=0)
        assert not np.any(np.all(others <= f, axis=1) & np.any(others < f, axis=1))
    S = np.array([p.f for p in sweep])
    assert set(res.active_front) == {res.points.index(sweep[j]) for j in non_dominated(S)}
    extremes = study.front_F.min(axis=0)
    for j in range(3):  # each objective's best sweep point weights that objective most, and beats the passive extreme
        best = sweep[int(np.argmin(S[:, j]))]
        assert best.weighting is not None and int(np.argmax(best.weighting)) == j
        assert best.f[j] < extremes[j]
    assert res.hv_active == pytest.approx(hypervolume(F, study))
    assert res.hv_passive == pytest.approx(hypervolume(study.front_F, study))
    assert res.hv_active > res.hv_passive > 0.0


def _run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    try:
        code = main([*args, "--no-progress"])
    except SystemExit as exc:  # argparse's one-line errors
        code = int(exc.code or 0)
    return code, capsys.readouterr().err


@pytest.mark.slow
def test_cli_writes_the_file_set_and_refuses_to_overwrite(study_dir: Path, tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    out = tmp_path / "out"
    args = ["--study", str(study_dir), "--policies", "passive,skyhook", "--lqr-sweep", "3", "--sweep-designs", "centre",
            "--out", str(out)]  # fmt: skip
    code, err = _run(args, capsys)
    assert code == 0, err
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == sorted(OUTPUT_FILES)
    with open(out / "pareto.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["policy"] for r in rows][:2] == ["passive", "skyhook"] and len(rows) == 5
    assert {"f1 [m/s^2]", "f2 [m]", "f3 [m]", "power [W]", "dominated_by_passive_front"} <= set(rows[0])
    data = json.loads((out / "pareto.json").read_text())
    assert data["hv_active"] > 0 and data["hv_passive"] > 0 and data["passive_check_max_rel_diff"] < PASSIVE_TOLERANCE
    assert "moves the" in (out / "pareto.md").read_text()
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    code, err = _run(args, capsys)
    assert code == 2 and "--overwrite" in err and len(err.strip().splitlines()) == 1
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before


@pytest.mark.parametrize("extra", [["--lqr-sweep", "1"], ["--lqr-sweep", "many"], ["--actuators", "hydraulic"],
                                   ["--sweep-designs", "corner"], ["--policies", "nonsense"],
                                   ["--control-dt", "0.0015"]])  # fmt: skip
def test_bad_options_one_line_nothing_written(study_dir: Path, tmp_path: Path, extra: list[str],
                                              capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    out = tmp_path / "out"
    code, err = _run(["--study", str(study_dir), "--out", str(out), *extra], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


def test_no_study_in_dir(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    code, err = _run(["--study", str(empty)], capsys)
    assert code == 2 and "no NSGA-II study" in err and len(err.strip().splitlines()) == 1
    assert list(empty.iterdir()) == []
    code, err = _run(["--study", str(tmp_path / "missing")], capsys)
    assert code == 2 and "no such directory" in err


@pytest.mark.skipif(not (PPO / "model.zip").is_file(), reason="no committed PPO model")
def test_learned_policy_at_another_speed_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    other = _study(tmp_path, speed=20.0)
    code, err = _run(["--study", str(other), "--policies", f"passive,ppo:{PPO}"], capsys)
    assert code == 2 and "trained at 24.4 m/s" in err and len(err.strip().splitlines()) == 1
    assert not (other / "pareto").exists()
