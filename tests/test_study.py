"""The NSGA-II study: reproducibility, kill-and-resume, outputs, paper check, bad input."""

from __future__ import annotations

import csv
import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import halfcar_env as hc
from halfcar_env.util.io import read_csv
from halfcar_env.util.lock import LOCK_NAME
from nsga2_study.checkpoint import CHECKPOINT_NAME, load_checkpoint, save_checkpoint
from nsga2_study.figures import FIGURE_NAMES
from nsga2_study.problem import EnvSettings, HalfCarDesignProblem, StudySettings, design_env
from nsga2_study.run import RunOptions, main, run_study

REPO = Path(__file__).resolve().parents[1]
SMALL = ["--pop-size", "24", "--generations", "15", "--quiet", "--no-figures"]


def _run(*args: str) -> int:
    return main(["run", *args])


def _snapshot(d: Path) -> dict[str, str]:
    """Digest of every output file (not the run lock, which names the latest holder)."""
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(d.iterdir())
            if p.is_file() and p.name != LOCK_NAME}


def _children(pid: int) -> list[int]:
    """PIDs whose parent is ``pid`` (Linux /proc; empty elsewhere)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def _cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run([sys.executable, "-m", "nsga2_study", *args], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=timeout)  # fmt: skip


@pytest.fixture(scope="module")
def quick(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The README's --quick run, shared by the output tests."""
    out = tmp_path_factory.mktemp("quick")
    assert _run("--quick", "--out", str(out), "--quiet") == 0
    return out


# ------------------------------------------------------------------ the problem


def test_problem_is_vectorised_and_matches_the_core() -> None:
    settings = EnvSettings()
    problem = HalfCarDesignProblem(settings)
    assert not problem.elementwise and problem.n_var == 6 and problem.n_obj == 3
    np.testing.assert_array_equal(problem.xl, hc.DESIGN_LOWER)
    np.testing.assert_array_equal(problem.xu, hc.DESIGN_UPPER)
    rng = np.random.default_rng(5)
    X = hc.DESIGN_LOWER + rng.random((7, 6)) * (hc.DESIGN_UPPER - hc.DESIGN_LOWER)
    F = problem.evaluate(X)
    env = design_env(settings)
    assert type(env).__name__ == "HalfCarRoadEnv" and env.config.mode == "design"  # the real env, unwrapped
    np.testing.assert_array_equal(F, hc.evaluate_designs(X, env.road, env.speed, env.dt, env.params))
    assert problem.eval_calls == 1 and problem.eval_designs == 7


def test_hypervolume_reference_point_bounds_the_design_box() -> None:
    # The documented claim: every corner of the box evaluates inside the reference box.
    from itertools import product

    from nsga2_study.study import HV_REFERENCE, objective_scale

    corners = np.array([[hc.DESIGN_UPPER[j] if b[j] else hc.DESIGN_LOWER[j] for j in range(6)]
                        for b in product((0, 1), repeat=6)])  # fmt: skip
    F = design_env(EnvSettings()).evaluate(corners)
    assert np.all(F / objective_scale(StudySettings()) < HV_REFERENCE)


def test_settings_validation_messages() -> None:
    with pytest.raises(ValueError, match="pop_size"):
        StudySettings(pop_size=-5)
    with pytest.raises(ValueError, match="road_classes"):
        StudySettings(road_classes="AZ")
    a, b = StudySettings(), StudySettings(pop_size=100, dt=2e-3)
    assert [d[0] for d in a.differences(b)] == ["pop_size", "dt"]


# ------------------------------------------------------------ reproducibility


def test_same_seed_gives_byte_identical_front(tmp_path: Path) -> None:
    # The global NumPy RNG is scrambled differently before each run: results must
    # depend on --seed only (pymoo 0.6.2 draws from algorithm.random_state).
    np.random.seed(123)
    assert _run(*SMALL, "--seed", "7", "--out", str(tmp_path / "a")) == 0
    np.random.seed(999)
    np.random.random(17)
    assert _run(*SMALL, "--seed", "7", "--checkpoint-every", "4", "--out", str(tmp_path / "b")) == 0
    assert _run(*SMALL, "--seed", "8", "--out", str(tmp_path / "c")) == 0
    a = (tmp_path / "a" / "front.csv").read_bytes()
    assert a == (tmp_path / "b" / "front.csv").read_bytes()
    assert (tmp_path / "a" / "hypervolume.csv").read_bytes() == (tmp_path / "b" / "hypervolume.csv").read_bytes()
    assert a != (tmp_path / "c" / "front.csv").read_bytes()  # the seed matters


@pytest.mark.slow
def test_killed_and_resumed_equals_uninterrupted(tmp_path: Path) -> None:
    args = ["run", "--pop-size", "40", "--generations", "300", "--seed", "3", "--quiet", "--no-figures"]
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    assert main([*args, "--out", str(whole)]) == 0

    env = {**os.environ, "PYTHONPATH": str(REPO)}
    # the killed run computes its hypervolume in the helper process, the whole run inline:
    # the helper must neither change a number nor survive its parent's SIGKILL
    cmd = [sys.executable, "-m", "nsga2_study", *args, "--checkpoint-every", "5", "--hv-helper", "on", "--out", str(killed)]
    proc = subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ckpt = killed / CHECKPOINT_NAME
    deadline = time.monotonic() + 90
    while not ckpt.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.05)  # land somewhere between two checkpoints
    helpers = _children(proc.pid)
    assert helpers or not Path("/proc").exists(), "--hv-helper started no helper process"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL, "the run finished before it could be killed"
    deadline = time.monotonic() + 10
    while any(Path(f"/proc/{c}").exists() for c in helpers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(Path(f"/proc/{c}").exists() for c in helpers), "a helper outlived its killed parent"
    assert not (killed / "front.csv").exists()
    done = load_checkpoint(ckpt).generation
    assert 0 < done < 300

    assert main(["run", *args[1:], "--checkpoint-every", "5", "--resume", "--out", str(killed)]) == 0
    assert (killed / "front.csv").read_bytes() == (whole / "front.csv").read_bytes()
    assert (killed / "hypervolume.csv").read_bytes() == (whole / "hypervolume.csv").read_bytes()


def test_checkpoint_write_is_atomic(tmp_path: Path) -> None:
    path = tmp_path / CHECKPOINT_NAME
    settings = StudySettings(pop_size=4, generations=1)
    save_checkpoint(path, settings, {"state": 1}, 1)
    before = path.read_bytes()

    class Unpicklable:
        def __reduce__(self):  # type: ignore[no-untyped-def]
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        save_checkpoint(path, settings, Unpicklable(), 2)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == [CHECKPOINT_NAME]  # no temp file left


# -------------------------------------------------------------------- outputs


@pytest.mark.slow
def test_quick_writes_every_output(quick: Path) -> None:
    expected = {"front.csv", "hypervolume.csv", "extremes.csv", "road.csv", "report.md", "result.json",
                "study.json", CHECKPOINT_NAME, *FIGURE_NAMES}  # fmt: skip
    names = {p.name for p in quick.iterdir()}
    assert expected <= names, expected - names
    for n in expected:
        assert (quick / n).stat().st_size > 0, n
    header, front = read_csv(quick / "front.csv")
    assert header == ["k_s [N/m]", "c_s [N s/m]", "k_f [N/m]", "c_f [N s/m]", "k_r [N/m]", "c_r [N s/m]",
                      "f1 [m/s^2]", "f2 [m]", "f3 [m]"]  # fmt: skip
    assert front.shape[0] >= 10
    assert np.all(front[:, :6] >= hc.DESIGN_LOWER) and np.all(front[:, :6] <= hc.DESIGN_UPPER)
    with open(quick / "extremes.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert [r[0] for r in rows[1:]] == ["A", "B", "C", "D", "K"]
    assert [r[1] for r in rows[1:]][0] == "min-f1" and rows[-1][1] == "knee"
    road = hc.Road.from_csv(quick / "road.csv")
    assert road.length == pytest.approx(300.0)
    report = (quick / "report.md").read_text()
    assert "Table 3" in report and "Why the magnitudes differ" in report


def test_extremes_are_the_front_minima(quick: Path) -> None:
    _, front = read_csv(quick / "front.csv")
    ext = {r[0]: np.array(r[2:], dtype=float) for r in csv.reader(open(quick / "extremes.csv")) if r[0] != "point"}
    for point, j in (("A", 6), ("B", 7), ("D", 8)):
        assert ext[point][j] == front[:, j].min()
    np.testing.assert_array_equal(ext["A"], ext["C"])


def test_hypervolume_never_decreases(quick: Path) -> None:
    header, hv = read_csv(quick / "hypervolume.csv")
    col = {h: i for i, h in enumerate(header)}
    np.testing.assert_array_equal(hv[:, col["generation"]], np.arange(1, 61))
    assert np.all(np.diff(hv[:, col["evaluations"]]) > 0)
    assert np.all(np.diff(hv[:, col["hv"]]) >= 0.0)
    assert np.all(hv[:, col["hv"]] >= hv[:, col["hv_population"]])
    assert hv[-1, col["hv"]] > hv[0, col["hv"]]  # it did improve


def test_min_f1_is_at_least_as_good_as_paper_design_a(quick: Path) -> None:
    _, front = read_csv(quick / "front.csv")
    env = design_env(EnvSettings())
    f_paper_a = env.evaluate(np.array([hc.PAPER_DESIGNS["A"]]))[0]
    assert front[:, 6].min() <= f_paper_a[0]


# ------------------------------------------------------------------- Dask


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_front(tmp_path: Path) -> None:
    settings = StudySettings(pop_size=24, generations=12, seed=4)
    run_study(settings, tmp_path / "local", RunOptions(quiet=True, figures=False))
    run_study(settings, tmp_path / "dask", RunOptions(workers=2, n_chunks=3, quiet=True, figures=False))
    assert (tmp_path / "dask" / "front.csv").read_bytes() == (tmp_path / "local" / "front.csv").read_bytes()


@pytest.mark.slow
def test_seeds_summary(tmp_path: Path) -> None:
    assert _run("--pop-size", "12", "--generations", "4", "--seeds", "1,2,3", "--quiet", "--no-figures",
                "--out", str(tmp_path)) == 0  # fmt: skip
    header, rows = read_csv(tmp_path / "seeds.csv")
    assert rows[:, 0].tolist() == [1, 2, 3]
    import json

    s = json.loads((tmp_path / "summary.json").read_text())
    lo, hi = s["hypervolume_ci95"]
    assert lo <= s["hypervolume_mean"] <= hi
    assert s["hypervolume_mean"] == pytest.approx(rows[:, 1].mean())
    for k in (1, 2, 3):
        assert (tmp_path / f"seed-{k}" / "front.csv").exists()


# -------------------------------------------------------------- bad input


@pytest.mark.slow
def test_bad_values_and_unknown_options_exit_nonzero(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for args, needle in [
        (["--pop-size", "-5"], "--pop-size must be an int >= 4"),
        (["--generations", "abc"], "--generations must be an integer"),
        (["--seeds", "1,1"], "must not repeat"),
        (["--workers", "0"], "--workers must be an int >= 1"),
        (["--seed", "1", "--seeds", "2,3"], "not allowed with"),
        (["--resume", "--overwrite"], "not allowed with"),
        (["--chunks", "3"], "--chunks only applies with --workers"),
    ]:
        with pytest.raises(SystemExit) as exc:
            _run("--out", str(tmp_path / "x"), *args)
        assert exc.value.code == 2, args
        assert needle in capsys.readouterr().err, args
    r = _cli("run", "--out", str(tmp_path / "x"), "--bogus")  # the real process exit code
    assert r.returncode == 2 and "unrecognized arguments: --bogus" in r.stderr
    assert not (tmp_path / "x").exists()


def test_too_coarse_time_step_is_rejected(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert _run("--dt", "0.05", "--out", str(tmp_path / "dt"), "--quiet") == 1
    assert "dt = 0.05 s is too coarse" in capsys.readouterr().err


def test_unwritable_output_directory(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    assert _run(*SMALL, "--out", str(blocker / "sub")) == 1
    assert "cannot create output directory" in capsys.readouterr().err
    assert _run(*SMALL, "--out", str(blocker)) == 1
    assert "is not a directory" in capsys.readouterr().err
    assert blocker.read_text() == "not a directory"


def test_resume_with_other_settings_is_refused_and_changes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "study"
    assert _run(*SMALL, "--seed", "2", "--out", str(out)) == 0
    before = _snapshot(out)
    assert _run(*SMALL[:2], "--generations", "99", *SMALL[4:], "--seed", "3", "--resume", "--out", str(out)) == 1
    err = capsys.readouterr().err
    assert "--generations" in err and "--seed" in err and "--pop-size" not in err
    assert _run(*SMALL, "--seed", "2", "--out", str(out)) == 1  # no --resume on an existing study
    assert "already holds a study" in capsys.readouterr().err
    assert _snapshot(out) == before
    # resuming a finished study with the same settings only rewrites identical results
    assert _run(*SMALL, "--seed", "2", "--resume", "--out", str(out)) == 0
    after = _snapshot(out)
    for name in ("front.csv", "hypervolume.csv", "extremes.csv", "road.csv", CHECKPOINT_NAME):
        assert after[name] == before[name], name


def test_overwrite_replaces_a_study(tmp_path: Path) -> None:
    out = tmp_path / "study"
    assert _run(*SMALL, "--seed", "2", "--out", str(out)) == 0
    old = (out / "front.csv").read_bytes()
    assert _run(*SMALL, "--seed", "5", "--overwrite", "--out", str(out)) == 0
    assert (out / "front.csv").read_bytes() != old
    assert load_checkpoint(out / CHECKPOINT_NAME).settings.seed == 5
