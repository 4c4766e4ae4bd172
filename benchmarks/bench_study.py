"""NSGA-II study speed: the paper-scale run (200 x 3000) vs the same loop on scipy.signal.lsim.

Run:  .venv/bin/python benchmarks/bench_study.py            (full run, about a minute)
      .venv/bin/python benchmarks/bench_study.py --generations 300   (extrapolated x10)

Prints the wall time of the whole study (setup, 3000 generations, checkpoints every
100, every output and figure), the per-generation split (evaluation through the
env's design mode / hypervolume bookkeeping / pymoo's own work / checkpoints), the
peak RSS of the process, the wall time of ``--quick`` as a fresh process (what the
README's command costs), and a named baseline measured side by side: the identical
NSGA-II loop whose Problem evaluates each design with ``scipy.signal.lsim`` (the
same model and road, from ``bench_core.lsim_objectives``), run for a few generations
and extrapolated linearly to the same length. The machine is shared and noisy: the
load average is printed with the results.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))  # bench_core: the lsim baseline of the core benchmark
sys.path.insert(0, str(REPO))

# The heavy imports live inside the functions: the archive's helper process is
# started with multiprocessing "spawn", which re-imports this script as __mp_main__;
# a light top level keeps the helper's memory what it is under the real CLI.


def baseline_ms_per_generation(pop_size: int, generations: int) -> tuple[float, float]:
    """(ms/generation, evaluation ms/generation) of the NSGA-II loop on lsim."""
    from bench_core import lsim_objectives

    from nsga2_study.problem import HalfCarDesignProblem, StudySettings, design_env
    from nsga2_study.study import StudyRun, run_generations

    class LsimProblem(HalfCarDesignProblem):
        """The same Problem, but each design integrated by scipy.signal.lsim (the baseline)."""

        def _evaluate(self, X: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
            t0 = time.perf_counter()
            env = design_env(self.settings)
            inputs = env.road.sample(env.speed, env.dt, env.params.wheelbase)
            out["F"] = np.array([lsim_objectives(x, inputs, env.params) for x in X])
            self.eval_seconds += time.perf_counter() - t0
            self.eval_calls += 1
            self.eval_designs += len(X)

    run = StudyRun.fresh(StudySettings(pop_size=pop_size, generations=generations, seed=1))
    run.algorithm.problem.__class__ = LsimProblem  # same object and state, only _evaluate differs
    t0 = time.perf_counter()
    run_generations(run)
    wall = time.perf_counter() - t0
    return 1e3 * wall / generations, 1e3 * run.problem.eval_seconds / generations


def quick_wall_seconds() -> float:
    """Wall time of ``python -m nsga2_study run --quick`` in a fresh process."""
    with tempfile.TemporaryDirectory() as d:
        env = {**os.environ, "PYTHONPATH": str(REPO)}
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "nsga2_study", "run", "--quick", "--quiet", "--out", d],
                       cwd=REPO, env=env, check=True)  # fmt: skip
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pop", type=int, default=200)
    ap.add_argument("--generations", type=int, default=3000, help="generations actually run (default: the full 3000)")
    ap.add_argument("--baseline-generations", type=int, default=2)
    ap.add_argument("--skip-baseline", action="store_true")
    ap.add_argument("--hv-helper", choices=("auto", "on", "off"), default="auto",
                    help="archive hypervolume in a helper process (auto: from 500 generations, as the CLI)")
    args = ap.parse_args()
    paper_generations = 3000

    import halfcar_env as hc
    from nsga2_study.problem import StudySettings
    from nsga2_study.run import RunOptions, run_study

    settings = StudySettings(pop_size=args.pop, generations=args.generations, seed=1)
    hc.evaluate_designs(hc.DEFAULT_DESIGN, hc.Road.iso8608("A", 10.0, seed=0))  # load numba's cache
    load0 = os.getloadavg()
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        (result,) = run_study(settings, d, RunOptions(quiet=True, figures=True,
                                                      hv_helper={"auto": None, "on": True, "off": False}[args.hv_helper]))
        wall = time.perf_counter() - t0
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    load1 = os.getloadavg()
    t = result["timings_this_session"]
    helper_mb = t["helper_peak_rss_mb"]  # VmHWM of the archive helper (0 if it ran inline)
    scale = paper_generations / args.generations
    fixed = wall - t["loop_seconds"]  # setup, outputs and figures happen once
    full = fixed + t["loop_seconds"] * scale
    quick = quick_wall_seconds()

    print(f"NSGA-II study, population {args.pop} x {args.generations} generations "
          f"({args.pop * args.generations:,} evaluations), dt = 1 ms, {12_296:,} steps per evaluation")  # fmt: skip
    print(f"  load average before/after: {load0[0]:.2f} / {load1[0]:.2f} (2 cores)")
    print(f"  wall time, whole study incl. setup, checkpoints, outputs, figures: {wall:7.1f} s")
    if scale != 1:
        print(f"  extrapolated to {paper_generations} generations:                     {full:7.1f} s"
              " (optimistic: the archive, hence its hypervolume cost, grows with the generations)")
    print(f"  per generation: {t['ms_per_generation']:.2f} ms = evaluation {t['evaluation_ms_per_generation']:.2f}"
          f" + hypervolume/archive {t['recorder_ms_per_generation']:.2f} + pymoo {t['pymoo_ms_per_generation']:.2f}"
          f" + checkpoints {1e3 * t['checkpoint_seconds'] / max(t['generations_run'], 1):.2f}")  # fmt: skip
    print(f"  setup, outputs and figures (outside the loop): {fixed:.1f} s")
    helper = f", {helper_mb:.0f} MB the hypervolume helper process" if helper_mb else ""
    print(f"  peak RSS: {peak_mb:.0f} MB this process{helper} (target <= 500 MB)")
    print(f"  final hypervolume {result['hypervolume']:.6f}, front {result['front_size']} designs, "
          f"min f1 {result['extremes']['A']['f'][0]:.4f} m/s^2")  # fmt: skip
    print(f"--quick as a fresh process (60 x 60, every output): {quick:.1f} s")
    if not args.skip_baseline:
        ms, ms_eval = baseline_ms_per_generation(args.pop, args.baseline_generations)
        base_total = ms * paper_generations / 1e3
        ours_total = full
        print(f"baseline: the same loop on scipy.signal.lsim, {args.baseline_generations} generations measured: "
              f"{ms:,.0f} ms/generation ({ms_eval:,.0f} of it lsim)")  # fmt: skip
        print(f"  extrapolated to {paper_generations} generations: {base_total:,.0f} s = {base_total / 3600:.1f} h")
        print(f"RATIO baseline (lsim) / this study, paper-scale wall time: {base_total / ours_total:,.0f}x")
    print(f"TARGET full paper run <= 90 s: {'met' if full <= 90 else 'NOT met'} ({full:.1f} s)")


if __name__ == "__main__":
    main()
