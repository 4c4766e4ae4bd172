"""The benchmark leaderboard: ``python -m baselines.leaderboard``.

    python -m baselines.leaderboard --suite quick \
        --policies passive,skyhook,groundhook,hybrid,lqr,ppo:runs/ppo0 --out results/quick

Every policy drives every episode of the suite it can (same road and seed for all);
the reference passive car always runs. Outputs in ``--out`` (see
:mod:`baselines.report`, :mod:`baselines.plots`): ``leaderboard.md``,
``leaderboard.csv``, ``leaderboard.json``, ``improvement.csv``, ``scores.png``,
``profiles.png``, ``psd.png``, ``traces.png``.

Failure policy: the suite, every policy (model files are loaded) and the output
directory are validated before any episode runs; all files are rendered in memory
and written only at the end, each atomically, so an error leaves no partial
leaderboard behind. Exit status: 0 success, 2 bad input, 1 failure while running.

``--workers N`` runs the episodes on a Dask ``LocalCluster`` of N processes,
``--scheduler ADDRESS`` on an existing cluster (``halfcar_env.util.distributed``);
in-process is the default. The results do not depend on the choice.
"""

from __future__ import annotations

import shutil
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import halfcar_env
from halfcar_env.util.cli import OneLineArgumentParser, int_option
from halfcar_env.util.io import OutputDirectoryError, check_output_path, remove_leftovers, write_file_set
from halfcar_env.util.lock import OutputLock, OutputLockedError

from . import evaluate
from .controllers import Controller, Passive
from .policies import PolicyError, make_policies
from .report import render
from .suites import Suite, SuiteError, load_suite

__all__ = ["LeaderboardError", "OUTPUT_FILES", "main", "run_leaderboard"]

OUTPUT_FILES = ("leaderboard.md", "leaderboard.csv", "leaderboard.json", "improvement.csv", "scores.png",
                "profiles.png", "psd.png", "traces.png")
REFERENCE = "passive"


class LeaderboardError(ValueError):
    """Bad input to the leaderboard (the message says what and how to fix it)."""


def _check_out(out: Path, overwrite: bool) -> None:
    """``out`` is (or can become) a writable directory holding no leaderboard, unless ``overwrite``."""
    try:
        check_output_path(out)
    except OutputDirectoryError as exc:
        raise LeaderboardError(f"--out: {exc}") from None
    existing = [n for n in OUTPUT_FILES if (out / n).exists()]
    if existing and not overwrite:
        raise LeaderboardError(f"--out {out} already holds a leaderboard ({', '.join(existing)}); "
                               f"pass --overwrite to replace it, or choose another --out")  # fmt: skip


def _policy_meta(ctrl: Controller) -> dict[str, Any]:
    """What a leaderboard records about a policy: tuned gains, a learned policy's training runs."""
    out: dict[str, Any] = {}
    members = getattr(ctrl, "members", None)
    if members:
        out["train_seeds"] = [s for s, _ in members]
        out["training"] = [{k: m.config.get(k) for k in ("timesteps", "seed", "wall_time_s", "env_kwargs")}
                           for _, m in members]  # fmt: skip
    elif hasattr(ctrl, "config") and isinstance(ctrl.config, dict):
        out["training"] = [{k: ctrl.config.get(k) for k in ("timesteps", "seed", "wall_time_s", "env_kwargs")}]
    return out


def check_episode_envs(suite: Suite, controllers: Sequence[Controller]) -> None:
    """Every env a policy would drive on the suite, validated before any episode runs."""
    for ctrl in controllers:
        for sc in suite.scenarios:
            if evaluate.compatibility(ctrl, sc) is None:
                try:
                    evaluate.check_env_kwargs(ctrl, sc)
                except ValueError as exc:
                    raise LeaderboardError(str(exc)) from None


def _write_all(out: Path, files: dict[str, bytes]) -> None:
    """Replace the leaderboard set in ``out``: all new files or, on any failure, all old ones."""
    write_file_set(out, {n: files[n] for n in OUTPUT_FILES if n in files}, remove=OUTPUT_FILES)


def run_leaderboard(suite: Suite, controllers: Sequence[Controller], *, client: Any = None,
                    splits: Sequence[str] | None = None, plots: bool = True, chunk: int = 4,
                    progress: bool = False, specs: Sequence[str] | None = None) -> dict[str, bytes]:  # fmt: skip
    """Run the suite and render the leaderboard files (nothing is written here).

    ``specs`` are the policy spec strings matching ``controllers`` (needed on Dask
    so the workers can rebuild the controllers).
    """
    splits = [s for s in suite.seeds if splits is None or s in splits]
    ctrl_by_name = {c.name: c for c in controllers}
    spec_by_name = dict(zip(ctrl_by_name, specs or list(ctrl_by_name)))
    if REFERENCE not in ctrl_by_name:
        ctrl_by_name = {REFERENCE: Passive(), **ctrl_by_name}
        spec_by_name = {REFERENCE: REFERENCE, **spec_by_name}
    elif getattr(ctrl_by_name[REFERENCE], "design", None) is not None:
        raise LeaderboardError(f"policy name {REFERENCE!r} is reserved for the reference passive car")
    episodes = [e for sp in splits for e in suite.episodes(sp)]
    trace_split = "public" if "public" in splits else splits[0]
    tasks = evaluate.make_tasks(list(spec_by_name.values()), episodes, suite.trace_scenario, chunk, trace_split)
    by_spec = {spec_by_name[n]: c for n, c in ctrl_by_name.items()}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(tasks), desc=f"{suite.name}", unit="task", file=sys.stderr)
    results = evaluate.run_tasks(tasks, by_spec, client=client,
                                 on_result=(lambda i, r: bar.update(1)) if bar is not None else None)  # fmt: skip
    if bar is not None:
        bar.close()
    ref = [r for r in results if r.policy == REFERENCE]
    meta = {
        "suite": suite.name,
        "suite_version": suite.version,
        "suite_sha256": suite.sha256,
        "package_version": halfcar_env.__version__,
        "n_scenarios": len(suite.scenarios),
        "scenarios": [{"name": s.name, **{k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in s.env_kwargs}}
                      for s in suite.scenarios],  # fmt: skip
        "seeds": {k: list(v) for k, v in suite.seeds.items() if k in splits},
        "reference": REFERENCE,
        "trace_episodes": {"scenario": suite.trace_scenario, "split": trace_split,
                           "seeds": list(suite.seeds[trace_split])},
        "policies": [{"policy": c.name, "privileged": c.privileged, "description": c.description,
                      **_policy_meta(c)} for c in ctrl_by_name.values()],  # fmt: skip
    }
    return render(meta, results, ref, ctrl_by_name, [s.name for s in suite.scenarios], splits,
                  suite.trace_scenario, plots=plots)  # fmt: skip


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point; returns the exit status."""
    ap = OneLineArgumentParser(
        prog="python -m baselines.leaderboard",
        description="Score policies against the passive car on a benchmark suite of HalfCarRoad-v0 scenarios.",
        epilog="policies: passive, skyhook[-onoff], groundhook[-onoff], hybrid[-onoff] (tuned gains), lqr, "
        "lqr-preview, mpc, lqr-ct, ppo:PATH, sac:PATH, td3:PATH (a baselines.train output directory or model.zip; "
        "a glob such as ppo:runs/ppo-seed* scores the matching training seeds as one policy), "
        "nsga2-knee:PATH, nsga2-min-f1:PATH (an NSGA-II study directory or its extremes.csv). "
        "SB3 model files are pickles: load them only from trusted places. "
        "Exit status: 0 ok, 2 bad input, 1 failure while running (no files written).",
    )
    ap.add_argument("--suite", required=True, help="quick, standard, or a path to a suite .yaml")
    ap.add_argument("--policies", default="passive,skyhook,groundhook,hybrid,lqr",
                    help="comma-separated policy specs (see baselines.policies)")
    ap.add_argument("--out", required=True, help="output directory (locked while the leaderboard runs)")
    ap.add_argument("--overwrite", action="store_true", help="replace a leaderboard already in --out")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int_option("--workers", 1), default=None,
                   help="run on a Dask LocalCluster of N workers")
    g.add_argument("--scheduler", default=None, help="run on the Dask cluster at this address")
    ap.add_argument("--split", choices=("all", "public", "held_out"), default="all",
                    help="seed sets to run (default: all; held-out results are reported separately)")
    ap.add_argument("--chunk", type=int_option("--chunk", 1), default=4, help="episodes per Dask task")
    ap.add_argument("--no-plots", action="store_true", help="skip scores.png, profiles.png, psd.png, traces.png")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    try:
        if args.workers is not None and args.scheduler is not None:
            raise LeaderboardError("pass --workers or --scheduler, not both")
        suite = load_suite(args.suite)
        splits = None if args.split == "all" else [args.split]
        if splits and splits[0] not in suite.seeds:
            raise LeaderboardError(f"suite {suite.name!r} has no {splits[0]!r} seeds")
        specs = [s.strip() for s in args.policies.split(",") if s.strip()]
        controllers = make_policies(specs)
        check_episode_envs(suite, controllers)
        out = Path(args.out)
        _check_out(out, args.overwrite)
    except (SuiteError, PolicyError, LeaderboardError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    try:
        with OutputLock(out, "leaderboard"):
            remove_leftovers(out)
            _check_out(out, args.overwrite)  # again, now that no other run can change it
            from halfcar_env.util.distributed import dask_client

            with dask_client(workers=args.workers, scheduler=args.scheduler) as client:
                files = run_leaderboard(suite, controllers, client=client, splits=splits, plots=not args.no_plots,
                                        chunk=args.chunk, progress=not args.no_progress, specs=specs)  # fmt: skip
            _write_all(out, files)
    except (LeaderboardError, OutputLockedError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # report, leave the previous leaderboard as it was, non-zero exit
        print(f"error: the leaderboard failed, no files written (a previous leaderboard in {out} is intact): "
              f"{type(exc).__name__}: {exc}", file=sys.stderr)  # fmt: skip
        return 1
    finally:
        if created and not any(p.name in OUTPUT_FILES for p in out.iterdir()):
            shutil.rmtree(out, ignore_errors=True)
    print(files["leaderboard.md"].decode())
    print(f"wrote {', '.join(n for n in OUTPUT_FILES if n in files)} to {out} in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
