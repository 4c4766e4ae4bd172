"""Reliability guarantees of the CLIs and of runs: one-line errors, no lost or mixed files.

The study CLI (absurd options, an empty ``--out``, two runs into one ``--out``, corrupt
checkpoints), the leaderboard (corrupt models, bad suites, no silent overwrite, a full
disk), the training CLI's validation, leftovers of killed runs (SIGKILL, live writers)
and the fsync of a directory after an atomic rename.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import shutil
import stat
import subprocess
import sys
import time
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from halfcar_env.util import io as hio

REPO = Path(__file__).resolve().parents[1]
TINY_STUDY = ["--pop-size", "8", "--generations", "3", "--segment-length", "20", "--no-figures", "--quiet"]


def _files(d: Path) -> dict[str, bytes]:
    """Every file under ``d`` by relative path, but the lock (whose content names the last holder)."""
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file() and p.name != ".lock"}


def _digest(d: Path) -> dict[str, str]:
    return {k: hashlib.sha256(v).hexdigest() for k, v in _files(d).items()}


def _one_line(err: str) -> str:
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}:\n{err}"
    return lines[0]


# ------------------------------------------------------------------ 3. study CLI


def _study_cli(*args: str, cwd: Path = REPO, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run(
        [sys.executable, "-m", "nsga2_study", "run", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.mark.parametrize(
    ("option", "fragment"),
    [
        (["--speed", "1e-310"], "--speed must be a finite number"),
        (["--dt", "1e-310"], "--dt must be a finite number"),
        (["--segment-length", "1e9"], "--segment-length must be a finite number"),
        (["--pop-size", "1000000000"], "memory budget"),
    ],
    ids=["speed", "dt", "segment-length", "pop-size"],
)
@pytest.mark.slow
def test_study_cli_rejects_absurd_values_in_one_line_and_writes_nothing(
    tmp_path: Path, option: list[str], fragment: str
) -> None:
    out = tmp_path / "study"
    t0 = time.perf_counter()
    r = _study_cli("--out", str(out), *TINY_STUDY, *option)
    assert r.returncode != 0
    line = _one_line(r.stderr)
    assert fragment in line and line.startswith(("nsga2_study: error", "python -m nsga2_study run: error"))
    assert not out.exists()
    assert time.perf_counter() - t0 < 30


@pytest.mark.slow
def test_study_cli_rejects_an_empty_out(tmp_path: Path) -> None:
    r = _study_cli("--out", "", *TINY_STUDY, cwd=tmp_path)
    assert r.returncode == 2
    assert "--out must be a non-empty path" in _one_line(r.stderr)
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ 4. concurrent studies


@pytest.mark.slow
def test_concurrent_studies_into_one_out(tmp_path: Path) -> None:
    """Two runs into one --out: one wins, the other fails at once naming it; no mixed files."""
    out = tmp_path / "study"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    args = [
        "--out",
        str(out),
        "--pop-size",
        "40",
        "--generations",
        "200",
        "--segment-length",
        "20",
        "--no-figures",
        "--quiet",
    ]
    procs, started = {}, {}
    for seed in (1, 2):
        started[seed] = time.perf_counter()
        procs[seed] = subprocess.Popen(
            [sys.executable, "-m", "nsga2_study", "run", *args, "--seed", str(seed)],
            cwd=REPO,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        time.sleep(0.05)
    results: dict[int, tuple[int, str, float, bool]] = {}
    while len(results) < 2:
        for seed, p in procs.items():
            if seed not in results and p.poll() is not None:
                other = procs[3 - seed]
                _, err = p.communicate()
                results[seed] = (p.returncode, err, time.perf_counter() - started[seed], other.poll() is None)
        time.sleep(0.02)
    winners = [s for s, r in results.items() if r[0] == 0]
    assert len(winners) == 1, results
    win, lose = winners[0], 3 - winners[0]
    code, err, elapsed, other_running = results[lose]
    assert code == 1 and other_running, "the loser must fail while the winner still runs"
    line = _one_line(err)
    assert "in use by another study" in line and f"pid {procs[win].pid}" in line
    assert elapsed < results[win][2]
    # the directory holds exactly the winner's study
    assert json.loads((out / "study.json").read_text())["settings"]["seed"] == win
    result = json.loads((out / "result.json").read_text())
    assert result["settings"]["seed"] == win
    front = (out / "front.csv").read_text().splitlines()
    assert len(front) - 1 == result["front_size"]
    assert {p.name for p in out.iterdir()} == {
        ".lock",
        "study.json",
        "checkpoint.pkl",
        "front.csv",
        "hypervolume.csv",
        "extremes.csv",
        "road.csv",
        "report.md",
        "result.json",
    }
    from nsga2_study.run import main

    alone = tmp_path / "alone"
    assert main(["run", *args[:1], str(alone), *args[2:], "--seed", str(win)]) == 0
    assert (alone / "front.csv").read_bytes() == (out / "front.csv").read_bytes()


# ------------------------------------------------------------------ 5. checkpoint schema


@pytest.fixture(scope="module")
def finished_study(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from nsga2_study.run import main

    out = tmp_path_factory.mktemp("finished") / "study"
    assert main(["run", "--out", str(out), *TINY_STUDY]) == 0
    return out


def _edit(payload: dict[str, Any], case: str) -> Any:
    if case == "no-generation":
        del payload["generation"]
    elif case == "no-versions":
        del payload["versions"]
    elif case == "algorithm-none":
        payload["algorithm"] = None
    elif case == "settings-without-dt":
        del payload["settings"]["dt"]
    elif case == "other-pymoo":
        payload["versions"]["pymoo"] = "0.5.0"
    elif case == "generation-str":
        payload["generation"] = "3"
    elif case == "generation-mismatch":
        payload["generation"] = 2
    elif case == "not-a-dict":
        return [payload]
    return payload


CHECKPOINT_CASES = {
    "no-generation": "lacks generation",
    "no-versions": "lacks versions",
    "algorithm-none": "algorithm must be a pymoo NSGA2, got NoneType",
    "settings-without-dt": "missing study settings: dt",
    "other-pymoo": "pymoo '0.5.0'",
    "generation-str": "generation must be an int",
    "generation-mismatch": "generation 2 but 3 generations recorded",
    "not-a-dict": "is not a format-1 nsga2_study checkpoint",
    "truncated": "cannot read checkpoint",
}


@pytest.mark.parametrize("case", sorted(CHECKPOINT_CASES))
def test_resume_from_a_bad_checkpoint(tmp_path: Path, finished_study: Path, case: str, capsys) -> None:
    from nsga2_study.checkpoint import CHECKPOINT_NAME
    from nsga2_study.run import main

    out = tmp_path / "study"
    shutil.copytree(finished_study, out)
    ckpt = out / CHECKPOINT_NAME
    if case == "truncated":
        ckpt.write_bytes(ckpt.read_bytes()[:500])
    else:
        with open(ckpt, "rb") as f:
            payload = pickle.load(f)
        ckpt.write_bytes(pickle.dumps(_edit(payload, case)))
    before = _digest(out)
    capsys.readouterr()
    assert main(["run", "--out", str(out), *TINY_STUDY, "--resume"]) == 1
    line = _one_line(capsys.readouterr().err)
    assert line.startswith("nsga2_study: error:") and CHECKPOINT_CASES[case] in line and str(ckpt) in line
    assert _digest(out) == before


def test_resume_of_an_intact_checkpoint_still_works(tmp_path: Path, finished_study: Path) -> None:
    """The schema check accepts what save_checkpoint writes (the cases above are not vacuous)."""
    from nsga2_study.run import main

    out = tmp_path / "study"
    shutil.copytree(finished_study, out)
    assert main(["run", "--out", str(out), *TINY_STUDY, "--resume"]) == 0
    assert (out / "front.csv").read_bytes() == (finished_study / "front.csv").read_bytes()


# ------------------------------------------------------------------ 6. leaderboard


def _leaderboard(args: list[str], capsys) -> tuple[int, str]:
    from baselines.leaderboard import main

    capsys.readouterr()
    code = main([*args, "--no-progress"])
    return code, capsys.readouterr().err


@pytest.mark.parametrize("kind", ["random-bytes", "empty-zip"])
def test_leaderboard_rejects_a_corrupt_model(tmp_path: Path, tiny_suite: Path, kind: str, capsys) -> None:
    run = tmp_path / "ppo-run"
    run.mkdir()
    model = run / "model.zip"
    if kind == "random-bytes":
        model.write_bytes(np.random.default_rng(0).bytes(4096))
    else:
        zipfile.ZipFile(model, "w").close()
    out = tmp_path / "lb"
    code, err = _leaderboard(["--suite", str(tiny_suite), "--policies", f"ppo:{run}", "--out", str(out)], capsys)
    assert code == 2
    line = _one_line(err)
    assert "cannot load model" in line and str(model) in line
    assert not out.exists()


def test_leaderboard_suite_kwargs_are_validated(tmp_path: Path, tiny_suite: Path, capsys) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(tiny_suite.read_text().replace("speed: 20.0}", "speed: 20.0, actuator_delay: -3}"))
    out = tmp_path / "lb"
    code, err = _leaderboard(["--suite", str(bad), "--out", str(out), "--no-plots"], capsys)
    assert code == 2
    line = _one_line(err)
    assert "actuator_delay must be an int >= 0" in line and str(bad) in line
    assert not out.exists()
    good = tmp_path / "good.yaml"
    good.write_text(tiny_suite.read_text().replace("speed: 20.0}", "speed: 20.0, terminate_on_limit: true}"))
    code, err = _leaderboard(["--suite", str(good), "--policies", "skyhook", "--out", str(out), "--no-plots"], capsys)
    assert code == 0, err
    assert json.loads((out / "leaderboard.json").read_text())["scenarios"][0]["terminate_on_limit"] is True


def test_leaderboard_does_not_overwrite_without_the_flag(tmp_path: Path, tiny_suite: Path, capsys) -> None:
    out = tmp_path / "lb"
    args = ["--suite", str(tiny_suite), "--out", str(out), "--no-plots"]
    assert _leaderboard([*args, "--policies", "skyhook"], capsys)[0] == 0
    before = _files(out)
    code, err = _leaderboard([*args, "--policies", "groundhook"], capsys)
    assert code == 2 and "already holds a leaderboard" in _one_line(err)
    assert _files(out) == before


# ------------------------------------------------------------------ 7. full disk


def _tmpfs_usable() -> str:
    """'' if this process may mount a tmpfs, else the reason."""
    if not sys.platform.startswith("linux") or os.geteuid() != 0:
        return "mounting a tmpfs needs root on Linux"
    probe = Path(os.environ.get("TMPDIR", "/tmp")) / f"halfcar-tmpfs-probe-{os.getpid()}"
    probe.mkdir(exist_ok=True)
    try:
        r = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(probe)], capture_output=True, text=True, timeout=30
        )
        if r.returncode != 0:
            return f"cannot mount a tmpfs here: {r.stderr.strip() or r.returncode}"
        subprocess.run(["umount", str(probe)], check=True, timeout=30)
        return ""
    except (OSError, subprocess.SubprocessError) as exc:
        return f"cannot mount a tmpfs here: {exc}"
    finally:
        probe.rmdir()


@pytest.fixture()
def small_disk(tmp_path: Path, request: pytest.FixtureRequest) -> Iterator[Path]:
    """A 2 MB tmpfs, unmounted at the end."""
    reason = _tmpfs_usable()
    if reason:
        pytest.skip(reason)
    mnt = tmp_path / "disk"
    mnt.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mnt)], check=True, timeout=30)
    request.addfinalizer(lambda: subprocess.run(["umount", "-l", str(mnt)], timeout=30))
    yield mnt


def _fill(disk: Path, leave: int) -> Path:
    """A file taking all but ``leave`` bytes of the disk."""
    st = os.statvfs(disk)
    free = st.f_bavail * st.f_frsize
    filler = disk / "filler"
    with open(filler, "wb") as f:
        f.write(b"\0" * max(0, free - leave))
    return filler


def _leftovers(d: Path) -> list[str]:
    return sorted(p.name for pattern in hio.LEFTOVER_PATTERNS for p in d.glob(pattern))


@pytest.mark.slow
def test_full_disk_leaves_the_previous_leaderboard_complete(small_disk: Path, tiny_suite: Path, capsys) -> None:
    out = small_disk / "lb"
    args = ["--suite", str(tiny_suite), "--out", str(out)]
    code, err = _leaderboard([*args, "--policies", "skyhook"], capsys)
    assert code == 0, err
    old = _files(out)
    assert sum(map(len, old.values())) > 100_000  # plots: the new set cannot fit in what is left
    filler = _fill(small_disk, leave=40_000)
    code, err = _leaderboard([*args, "--policies", "groundhook", "--overwrite"], capsys)
    assert code == 1
    line = _one_line(err)
    assert "No space left on device" in line and "intact" in line
    assert _files(out) == old  # the old leaderboard.md/.csv/.json (and plots) complete, byte for byte
    json.loads(old["leaderboard.json"])
    assert _leftovers(out) == []
    filler.unlink()
    code, err = _leaderboard([*args, "--policies", "groundhook", "--overwrite"], capsys)
    assert code == 0, err
    new = _files(out)
    assert new.keys() == old.keys() and new["leaderboard.csv"] != old["leaderboard.csv"]
    assert b"groundhook" in new["leaderboard.csv"]
    assert _leftovers(out) == []


@pytest.mark.slow
def test_full_disk_resume_of_a_finished_study_keeps_its_outputs(small_disk: Path, capsys) -> None:
    from nsga2_study.run import main

    out = small_disk / "study"
    assert main(["run", "--out", str(out), *TINY_STUDY]) == 0
    old = _files(out)
    _fill(small_disk, leave=8_000)
    capsys.readouterr()
    assert main(["run", "--out", str(out), *TINY_STUDY, "--resume"]) == 1
    assert "No space left on device" in _one_line(capsys.readouterr().err)
    now = _files(out)
    assert now.keys() == old.keys()
    for name in ("front.csv", "hypervolume.csv", "extremes.csv", "road.csv", "checkpoint.pkl", "study.json"):
        assert now[name] == old[name], name
    json.loads(now["result.json"])  # complete (rewritten with the same study, or the old one)
    assert _leftovers(out) == []


# ------------------------------------------------------------------ 8. training CLI, leftovers


def _train_status(argv: list[str]) -> int:
    from baselines import train

    try:
        return train.main(argv)
    except SystemExit as exc:  # argparse errors
        return int(exc.code or 0)


def test_train_cli_validates_before_creating_anything(tmp_path: Path, capsys) -> None:
    a_file = tmp_path / "file"
    a_file.write_text("x")
    out = tmp_path / "run"
    cases = [
        (["--out", str(a_file)], "not a directory"),
        (["--out", str(out), "--n-envs", "0"], "--n-envs"),
        (["--out", str(out), "--seed", "-1"], "--seed"),
        (["--out", str(out), "--env-kwargs", "speed=-1"], "--env-kwargs: speed must be a finite number"),
        (["--out", str(out), "--env-kwargs", "wheels=4"], "unexpected keyword argument 'wheels'"),
        (["--out", str(out), "--timesteps", "0"], "--timesteps"),
    ]
    for argv, fragment in cases:
        capsys.readouterr()
        t0 = time.perf_counter()
        assert _train_status(["--algo", "ppo", "--no-progress", *argv]) == 2, argv
        assert fragment in _one_line(capsys.readouterr().err), argv
        assert time.perf_counter() - t0 < 10
        assert not out.exists(), argv
    assert a_file.read_text() == "x"


def _plant_leftovers(d: Path) -> None:
    d.mkdir(parents=True, exist_ok=True)
    (d / ".staging-xyz").mkdir()
    (d / ".staging-xyz" / "front.csv").write_text("half a file")
    (d / ".front.csv.123.tmp").write_text("half a file")


def test_study_removes_leftovers_of_a_killed_run(tmp_path: Path) -> None:
    from nsga2_study.run import main

    out = tmp_path / "study"
    _plant_leftovers(out)
    assert main(["run", "--out", str(out), *TINY_STUDY]) == 0
    assert _leftovers(out) == [] and (out / "front.csv").is_file()


def test_leaderboard_removes_leftovers_of_a_killed_run(tmp_path: Path, tiny_suite: Path, capsys) -> None:
    out = tmp_path / "lb"
    _plant_leftovers(out)
    code, err = _leaderboard(
        ["--suite", str(tiny_suite), "--policies", "skyhook", "--out", str(out), "--no-plots"], capsys
    )
    assert code == 0, err
    assert _leftovers(out) == [] and (out / "leaderboard.md").is_file()


def _stub_training(cfg: Any, out: Path, **_: Any) -> dict[str, bytes]:
    """What baselines.train saves, without the training: the env is still built and stepped."""
    env = gym.make("HalfCarRoad-v0", **dict(cfg.env_kwargs))
    env.reset(seed=cfg.seed)
    env.step(env.action_space.sample())
    env.close()
    return {"model.zip": b"stub", "config.json": b"{}\n"}


def test_train_removes_leftovers_of_a_killed_run(tmp_path: Path, monkeypatch, capsys) -> None:
    from baselines import train

    monkeypatch.setattr(train, "_train_files", _stub_training)
    out = tmp_path / "run"
    _plant_leftovers(out)  # what a SIGKILL while writing the file set leaves
    assert _train_status(["--algo", "ppo", "--no-progress", "--timesteps", "64", "--out", str(out)]) == 0
    assert _leftovers(out) == [] and (out / "model.zip").read_bytes() == b"stub"


def test_a_failed_training_run_leaves_no_directory(tmp_path: Path, monkeypatch, capsys) -> None:
    """Accepted by validation, failing once the env is built (a bump too sharp for dt at this speed):
    the directory the run created is removed again, lock file included (it was left behind)."""
    from baselines import train

    monkeypatch.setattr(train, "_train_files", _stub_training)
    out = tmp_path / "run"
    bump = "road_events=[{kind: bump, height: 0.01, length: 0.0625, position: 1.0}]"
    argv = ["--algo", "ppo", "--no-progress", "--timesteps", "64", "--out", str(out), "--env-kwargs", bump]
    capsys.readouterr()
    assert _train_status(argv) == 2
    assert "too coarse for the road" in _one_line(capsys.readouterr().err)
    assert not out.exists()


_LOCK_HOLDER = """
import sys, time
from halfcar_env.util.lock import OutputLock
with OutputLock(sys.argv[1], "study"):
    print("locked", flush=True)
    time.sleep(60)
"""


@pytest.mark.slow
def test_sigkill_releases_the_output_lock(tmp_path: Path) -> None:
    """The lock is an flock: the kernel drops it when its holder dies, even by SIGKILL, so a
    killed run never blocks the next one (which then removes the killed run's leftovers)."""
    from halfcar_env.util.lock import OutputLock, OutputLockedError

    out = tmp_path / "out"
    out.mkdir()
    holder = subprocess.Popen(
        [sys.executable, "-c", _LOCK_HOLDER, str(out)],
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "locked"
        with pytest.raises(OutputLockedError, match=f"pid {holder.pid}"), OutputLock(out, "test"):
            pass
    finally:
        holder.kill()
        holder.wait(timeout=30)
    assert holder.returncode == -9
    with OutputLock(out, "test"):  # at once: no stale lock
        pass


def test_leftovers_of_a_live_writer_are_kept(tmp_path: Path, tiny_suite: Path, capsys) -> None:
    """Leftovers are removed only under the lock: another live run's temporaries stay."""
    from halfcar_env.util.lock import OutputLock
    from nsga2_study.run import main

    out = tmp_path / "busy"
    _plant_leftovers(out)
    with OutputLock(out, "test"):
        capsys.readouterr()
        assert main(["run", "--out", str(out), *TINY_STUDY]) == 1
        assert "in use by another test" in _one_line(capsys.readouterr().err)
        code, err = _leaderboard(["--suite", str(tiny_suite), "--out", str(out), "--no-plots"], capsys)
        assert code == 2 and "in use by another test" in _one_line(err)
        assert _leftovers(out) == [".front.csv.123.tmp", ".staging-xyz"]
    assert sorted(p.name for p in out.iterdir()) == [".front.csv.123.tmp", ".lock", ".staging-xyz"]


def test_remove_leftovers_keeps_everything_else(tmp_path: Path) -> None:
    _plant_leftovers(tmp_path)
    (tmp_path / "front.csv").write_text("kept")
    (tmp_path / "staging-notes.txt").write_text("kept")
    assert hio.remove_leftovers(tmp_path) == [".front.csv.123.tmp", ".staging-xyz"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["front.csv", "staging-notes.txt"]


# ------------------------------------------------------------------ 9. durable renames


def test_atomic_write_fsyncs_the_file_and_then_its_directory(tmp_path: Path, monkeypatch) -> None:
    calls: list[str] = []
    real_fsync = os.fsync

    def recording_fsync(fd: int) -> None:
        calls.append("dir" if stat.S_ISDIR(os.fstat(fd).st_mode) else "file")
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", recording_fsync)
    target = tmp_path / "result.json"
    hio.atomic_write_text(target, "{}\n")
    assert target.read_text() == "{}\n"
    assert calls == ["file", "dir"], calls
    calls.clear()
    hio.write_file_set(tmp_path, {"a.csv": b"1\n", "b.csv": b"2\n"})
    assert calls == ["file", "file", "dir"], calls
    calls.clear()
    hio.atomic_write_text(target, "[]\n", fsync=False)
    assert calls == []


def test_a_failed_atomic_write_keeps_the_target(tmp_path: Path) -> None:
    target = tmp_path / "result.json"
    target.write_text("old\n")
    with pytest.raises(RuntimeError), hio.atomic_write(target) as f:
        f.write("new, half")
        raise RuntimeError("boom")
    assert target.read_text() == "old\n" and _leftovers(tmp_path) == []
