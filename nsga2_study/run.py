"""Command line and orchestration: ``python -m nsga2_study run --out DIR [options]``.

Every check that can fail (option values, the output directory, an existing study,
a resume whose settings differ from the checkpoint) runs *before* anything is
written, so a rejected command leaves every existing file as it was. Exit codes:
0 success, 1 a run-time error with a message (``nsga2_study: error: ...``),
2 a command-line error (argparse), 130 interrupted.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import halfcar_env as hc
from halfcar_env.params import DT_RANGE, SPEED_RANGE
from halfcar_env.road.iso8608 import SEGMENT_RANGE, check_classes
from halfcar_env.road.lead_in import check_run_in
from halfcar_env.util.cli import OneLineArgumentParser, arg_type, int_option
from halfcar_env.util.distributed import DistributedError, dask_client, map_tasks, total_threads
from halfcar_env.util.io import OutputDirectoryError, check_output_path, remove_leftovers
from halfcar_env.util.lock import LOCK_NAME, OutputLock, OutputLockedError
from halfcar_env.util.memory import check_memory
from halfcar_env.util.validate import real

from .checkpoint import (
    CHECKPOINT_NAME,
    STUDY_NAME,
    CheckpointError,
    SettingsMismatchError,
    check_same_settings,
    load_checkpoint,
    read_study_file,
    save_checkpoint,
    write_study_file,
)
from .problem import StudySettings

if TYPE_CHECKING:  # pragma: no cover
    from distributed import Client

__all__ = ["QUICK", "Plan", "RunOptions", "StudyExistsError", "build_parser", "execute", "main", "prepare", "run_study"]

#: The --quick profile (the README's default run): every output in a few seconds.
QUICK = {"pop_size": 60, "generations": 60, "checkpoint_every": 10}
DEFAULT_CHECKPOINT_EVERY = 100
#: Files a finished study writes besides its figures, study.json and the checkpoint.
OUTPUT_NAMES = ("front.csv", "hypervolume.csv", "extremes.csv", "road.csv", "report.md", "result.json")


class StudyExistsError(RuntimeError):
    """The output directory already holds a study and neither --resume nor --overwrite was given."""


@dataclass(frozen=True)
class Plan:
    """A validated study to execute (picklable: it travels to Dask workers for --seeds)."""

    settings: StudySettings
    out: Path
    mode: str  # "fresh", "resume" (from a checkpoint) or "done" (checkpoint at the last generation)
    start_generation: int = 0
    overwrite: bool = False


def prepare(settings: StudySettings, out: str | os.PathLike[str], *, resume: bool, overwrite: bool) -> Plan:
    """Decide how to run ``settings`` in the directory ``out``; writes nothing.

    Call it while holding ``out``'s :class:`OutputLock` (another run could otherwise
    change the directory between this check and the run). Raises StudyExistsError,
    SettingsMismatchError or CheckpointError with a message meant for the user.
    """
    path = Path(out)
    ckpt, study = path / CHECKPOINT_NAME, path / STUDY_NAME
    if resume:
        if ckpt.exists():
            state = load_checkpoint(ckpt)
            check_same_settings(state.settings, settings, f"{ckpt}")
            mode = "done" if state.generation >= settings.generations else "resume"
            return Plan(settings, path, mode, state.generation)
        if study.exists():  # killed before its first checkpoint: start again, same settings
            check_same_settings(read_study_file(study), settings, f"{study}")
        return Plan(settings, path, "fresh")
    if (ckpt.exists() or study.exists()) and not overwrite:
        raise StudyExistsError(
            f"{str(path)!r} already holds a study ({STUDY_NAME}/{CHECKPOINT_NAME}); "
            f"use --resume to continue it, --overwrite to replace it, or another --out"
        )
    return Plan(settings, path, "fresh", overwrite=overwrite)


@dataclass(frozen=True)
class RunOptions:
    """How a study runs (what it computes is :class:`StudySettings`); the CLI's flags."""

    seeds: tuple[int, ...] | None = None  # independent seeds, each in OUT/seed-<s>
    resume: bool = False
    overwrite: bool = False
    checkpoint_every: int = DEFAULT_CHECKPOINT_EVERY  # [generations]
    workers: int | None = None  # a Dask LocalCluster of this many processes
    scheduler: str | None = None  # or a running Dask scheduler's address
    n_chunks: int | None = None  # population chunks per generation on Dask
    quiet: bool = False  # no progress bar and no messages
    figures: bool = True
    hv_helper: bool | None = None  # archive hypervolume in a helper process (None: auto)


def execute(plan: Plan, options: RunOptions = RunOptions(), *, client: Client | None = None,
            position: int | None = None) -> dict[str, Any]:  # fmt: skip
    """Run (or finish) a prepared study and write its outputs; returns ``result.json``'s dict.

    The caller holds ``plan.out``'s lock. Leftovers of a killed run (temporaries) are
    removed first; a fresh run with ``overwrite`` removes the old study's files.
    """
    from .report import write_outputs
    from .study import StudyRun, run_generations

    remove_leftovers(plan.out)
    ckpt = plan.out / CHECKPOINT_NAME
    if plan.mode == "fresh":
        if plan.overwrite:
            # --overwrite: the old study's checkpoint must never be resumed into the new
            # one, and its outputs must not pass for the new study's if this run dies
            from .figures import FIGURE_NAMES

            for name in (CHECKPOINT_NAME, *OUTPUT_NAMES, *FIGURE_NAMES):
                (plan.out / name).unlink(missing_ok=True)
        run = StudyRun.fresh(plan.settings, client, options.n_chunks, options.hv_helper)
        write_study_file(plan.out / STUDY_NAME, plan.settings)
    else:
        state = load_checkpoint(ckpt)
        check_same_settings(state.settings, plan.settings, str(ckpt))  # the file may have changed since
        run = StudyRun.resumed(plan.settings, state.algorithm, state.generation, client, options.n_chunks,
                               options.hv_helper)  # fmt: skip

    def checkpoint(r: StudyRun) -> None:
        save_checkpoint(ckpt, r.settings, r.algorithm, r.generation)

    bar = None
    if not options.quiet and not run.finished:
        from tqdm.auto import tqdm

        bar = tqdm(total=plan.settings.generations, initial=run.generation, unit="gen",
                   desc=f"NSGA-II seed {plan.settings.seed}", position=position, leave=True,
                   dynamic_ncols=True, mininterval=0.2, file=sys.stderr)  # fmt: skip
    try:
        run_generations(run, checkpoint=checkpoint, checkpoint_every=options.checkpoint_every, progress=bar)
    finally:
        if bar is not None:
            bar.close()
    return write_outputs(run, plan.out, figures=options.figures)


def _execute_locked(plan: Plan, options: RunOptions) -> dict[str, Any]:
    """One seed of --seeds, holding its own directory's lock (in-process or on a Dask worker)."""
    plan.out.mkdir(exist_ok=True)
    with OutputLock(plan.out, "study"):
        return execute(plan, options)


def _execute_task(job: tuple[Plan, RunOptions]) -> dict[str, Any]:
    """One seed of --seeds on a Dask worker: in-process evaluation, no progress bar."""
    plan, options = job
    return _execute_locked(plan, replace(options, quiet=True, n_chunks=None))


def run_study(settings: StudySettings, out: str | os.PathLike[str], options: RunOptions = RunOptions()
              ) -> list[dict[str, Any]]:  # fmt: skip
    """The CLI's ``run`` as a function: one seed, or each of ``options.seeds`` in ``out/seed-<s>``.

    ``out`` is validated before anything is created, then created and locked for the
    whole run (a second run into it fails at once, naming the holder). With
    ``workers``/``scheduler`` a single seed sends each population to the cluster in
    chunks; several seeds run as one task each (every task evaluates in-process on its
    worker, so the output directory must be on a file system the workers share). If
    the run fails before it wrote anything, a directory it created is removed again.
    """
    path = check_output_path(out)
    check_study_memory(settings)
    created = not path.exists()
    path.mkdir(parents=True, exist_ok=True)
    try:
        with OutputLock(path, "study"):
            return _run_locked(settings, path, options)
    except BaseException:
        if created:
            _remove_if_only_lock(path)
        raise


def _run_locked(settings: StudySettings, path: Path, options: RunOptions) -> list[dict[str, Any]]:
    seeds = options.seeds
    remove_leftovers(path)
    if seeds:
        plans = []
        for s in seeds:
            sub = path / f"seed-{s}"
            check_output_path(sub)
            plans.append(prepare(replace(settings, seed=s), sub, resume=options.resume, overwrite=options.overwrite))
    else:
        plans = [prepare(settings, path, resume=options.resume, overwrite=options.overwrite)]
    for p in plans:
        if not options.quiet and p.mode != "fresh":
            print(f"resuming {p.out} at generation {p.start_generation} of {p.settings.generations}", file=sys.stderr)
    with dask_client(options.workers, options.scheduler) as client:
        if client is not None and not options.quiet:
            print(f"Dask: {total_threads(client)} worker thread(s) at {client.scheduler.address}", file=sys.stderr)
        if not seeds:
            results = [execute(plans[0], options, client=client)]
        elif client is None:
            results = [_execute_locked(p, options) for p in plans]
        else:
            results = _seeds_on_dask(plans, options, client)
    if seeds:
        from .report import write_seeds_summary

        write_seeds_summary(path, list(seeds), results)
    return results


def _remove_if_only_lock(path: Path) -> None:
    """Remove a directory this run created if nothing but its lock file is in it."""
    try:
        if {p.name for p in path.iterdir()} <= {LOCK_NAME}:
            shutil.rmtree(path, ignore_errors=True)
    except OSError:
        pass


def check_study_memory(settings: StudySettings) -> None:
    """Refuse a population the machine cannot hold, before anything is allocated or written.

    pymoo keeps ~2 kB per individual (an Individual object, X, F, ranks and crowding,
    parents and offspring: three populations' worth), the kernel O(population).
    """
    check_memory(3 * settings.pop_size * 2048, f"a population of {settings.pop_size}", "use a smaller --pop-size")


def _seeds_on_dask(plans: list[Plan], options: RunOptions, client: Client) -> list[dict[str, Any]]:
    bar = None
    if not options.quiet:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(plans), unit="seed", desc="NSGA-II seeds on Dask", file=sys.stderr)
    try:
        return map_tasks(_execute_task, [(p, options) for p in plans], client=client,
                         on_result=lambda i, r: bar.update(1) if bar is not None else None)  # fmt: skip
    finally:
        if bar is not None:
            bar.close()


# ----------------------------------------------------------------------- CLI


def _non_empty_path(text: str) -> str:
    if not text.strip():
        raise ValueError("--out must be a non-empty path (got '')")
    return text


def _seed_list(text: str) -> list[int]:
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise argparse.ArgumentTypeError(f"--seeds needs a comma-separated list of seeds, got {text!r}")
    seeds = [int_option("each seed", 0)(t) for t in items]
    if len(set(seeds)) != len(seeds):
        raise argparse.ArgumentTypeError(f"--seeds must not repeat a seed, got {text!r}")
    return seeds


def build_parser() -> argparse.ArgumentParser:
    """The ``nsga2_study`` argument parser."""
    parser = OneLineArgumentParser(
        prog="python -m nsga2_study",
        description="The paper's NSGA-II suspension study (Fossati & Miguel, section 5) on the half-car env.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = sub.add_parser("run", help="run (or resume) a study and write front, hypervolume, figures and report",
                       description="Run the three-objective NSGA-II study. Paper defaults: 200 x 3000.")  # fmt: skip
    p.add_argument("--out", required=True, metavar="DIR", type=arg_type(_non_empty_path, str),
                   help="output directory (created if missing; locked while the study runs)")
    p.add_argument("--pop-size", type=int_option("--pop-size", 4), metavar="N",
                   help="population size (default 200; --quick: 60)")
    p.add_argument("--generations", type=int_option("--generations", 1), metavar="G",
                   help="generations (default 3000; --quick: 60)")
    seeds = p.add_mutually_exclusive_group()
    # default None, not 1: argparse's conflict check compares with the default by
    # identity, so an explicit "--seed 1" would otherwise slip past --seeds
    seeds.add_argument("--seed", type=int_option("--seed", 0), default=None, help="NSGA-II seed (default 1)")
    seeds.add_argument("--seeds", type=_seed_list, metavar="S1,S2,...",
                       help="independent seeds, each in DIR/seed-S; summary with a 95%% CI of the hypervolume")
    p.add_argument("--quick", action="store_true",
                   help="the quick profile: 60 x 60, checkpoint every 10 (explicit options still win)")
    again = p.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true", help="continue the study in DIR from its checkpoint")
    again.add_argument("--overwrite", action="store_true", help="replace a study already in DIR")
    p.add_argument("--checkpoint-every", type=int_option("--checkpoint-every", 1), metavar="K",
                   help=f"checkpoint every K generations (default {DEFAULT_CHECKPOINT_EVERY}; --quick: 10)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int_option("--workers", 1), metavar="N",
                       help="start a Dask LocalCluster with N worker processes")
    where.add_argument("--scheduler", metavar="ADDRESS", help="join a running Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--chunks", type=int_option("--chunks", 1), metavar="N",
                   help="population chunks per generation on Dask (default: one per worker thread)")
    p.add_argument("--road-classes", type=arg_type(lambda v: check_classes(v, "--road-classes"), str), default="ABC",
                   metavar="LETTERS",
                   help="ISO 8608 classes of the road segments, in order (default ABC)")
    p.add_argument("--segment-length", type=arg_type(lambda v: real("--segment-length", v, SEGMENT_RANGE)), default=100.0,
                   metavar="M",
                   help="length of each road segment [m] (default 100; NOTES item 5)")
    p.add_argument("--road-seed", type=int_option("--road-seed", 0), default=0, help="road realisation (default 0)")
    p.add_argument("--speed", type=arg_type(lambda v: real("--speed", v, SPEED_RANGE)), default=hc.PAPER_SPEED,
                   help=f"speed [m/s] (default 24.4; {SPEED_RANGE.describe()})")
    p.add_argument("--dt", type=arg_type(lambda v: real("--dt", v, DT_RANGE)), default=1e-3,
                   help=f"time step [s] (default 0.001; {DT_RANGE.describe()})")
    p.add_argument("--run-in", type=arg_type(lambda v: check_run_in(v, "--run-in")), default=0.0, metavar="METRES",
                   help="drive this far over the road's lead-in before the objectives accumulate, so they carry "
                        "no start-up transient (default 0: the paper's start at rest; part of the settings a "
                        "resume must repeat)")  # fmt: skip
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--hv-helper", choices=("auto", "on", "off"), default="auto",
                   help="archive hypervolume in a helper process: auto = from 500 generations (default)")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no messages")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m nsga2_study``; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.chunks is not None and args.workers is None and args.scheduler is None:
        parser.error("--chunks only applies with --workers or --scheduler")
    quick = args.quick
    settings_kw = {
        "pop_size": args.pop_size or (QUICK["pop_size"] if quick else 200),
        "generations": args.generations or (QUICK["generations"] if quick else 3000),
        "seed": 1 if args.seed is None else args.seed,
        "road_classes": args.road_classes,
        "segment_length": args.segment_length,
        "road_seed": args.road_seed,
        "speed": args.speed,
        "dt": args.dt,
        "run_in": args.run_in,
    }
    every = args.checkpoint_every or (QUICK["checkpoint_every"] if quick else DEFAULT_CHECKPOINT_EVERY)
    try:
        settings = StudySettings(**settings_kw)
        _check_time_step(settings)
        options = RunOptions(
            seeds=tuple(args.seeds) if args.seeds else None, resume=args.resume, overwrite=args.overwrite,
            checkpoint_every=every, workers=args.workers, scheduler=args.scheduler, n_chunks=args.chunks,
            quiet=args.quiet, figures=not args.no_figures, hv_helper={"auto": None, "on": True, "off": False}[args.hv_helper],
        )  # fmt: skip
        results = run_study(settings, args.out, options)
    except KeyboardInterrupt:
        print("nsga2_study: interrupted; continue with the same command plus --resume", file=sys.stderr)
        return 130
    except (ValueError, OSError, RuntimeError) as exc:
        # OutputDirectoryError, StudyExistsError, SettingsMismatchError, CheckpointError,
        # DistributedError and invalid settings all carry a message for the user.
        kind = "" if isinstance(exc, (OutputDirectoryError, OutputLockedError, StudyExistsError, SettingsMismatchError,
                                      CheckpointError, DistributedError, ValueError)) else f"{type(exc).__name__}: "  # fmt: skip
        print(f"nsga2_study: error: {kind}{exc}", file=sys.stderr)
        return 1
    if not args.quiet:
        for r in results:
            s = r["settings"]
            print(f"seed {s['seed']}: {r['front_size']} designs on the front, hypervolume {r['hypervolume']:.6f}, "
                  f"min f1 {r['extremes']['A']['f'][0]:.4f} m/s^2")  # fmt: skip
        print(f"outputs in {args.out}")
    return 0


def _check_time_step(settings: StudySettings) -> None:
    """Reject a dt the core cannot integrate before any file is written (ValueError)."""
    from halfcar_env.simulate import check_time_step

    road = hc.Road.iso8608(settings.road_classes, settings.segment_length, seed=settings.road_seed)
    check_time_step(hc.DESIGN_UPPER[None, :].copy(), road.band, settings.speed, settings.dt, hc.VehicleParams())
