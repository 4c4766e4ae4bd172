"""Outputs of a finished study: CSV files, figures, ``result.json`` and ``report.md``.

``front.csv``        final non-dominated set, sorted by f1: the six design variables of
                     eq. (19) then f1-f3, units in the header.
``hypervolume.csv``  one row per generation (see :mod:`nsga2_study.study` for the
                     normalisation and the reference point).
``extremes.csv``     the paper's Table 3 layout: A = min f1 (f1-f2 plane), B = min f2,
                     C = min f1 (f1-f3 plane; the same design as A, as in the paper),
                     D = min f3, and K = the knee/compromise design.
``road.csv``         the road used: ``distance [m],height [m]`` at its nodes.

The knee K is the front member that minimises pymoo's achievement scalarising
function (``pymoo.decomposition.asf.ASF``) with equal weights, on the front
normalised to [0, 1] per objective by its own ideal and nadir: the design whose
worst normalised objective is best.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray
from pymoo.decomposition.asf import ASF

import halfcar_env as hc
from halfcar_env.road.csv import profile_text
from halfcar_env.util.io import atomic_write_text, csv_text, write_csv, write_file_set

from .compare import paper_comparison_markdown
from .problem import StudySettings, design_env
from .study import CROSSOVER_PROB, HV_COLUMNS, HV_REFERENCE, MUTATION_PROB_VAR, StudyRun

__all__ = [
    "DESIGN_HEADER",
    "OBJECTIVE_HEADER",
    "extreme_points",
    "knee_index",
    "run_in_effect",
    "write_outputs",
]

#: The run-in [m] the report probes when the study ran without one (issue 14): at 24.4
#: m/s about 20 s, over 10 decay times of the least-damped body mode in the box.
PROBE_RUN_IN: Final[float] = 500.0

DESIGN_HEADER = tuple(f"{n} [{u}]" for n, u in zip(hc.DESIGN_NAMES, hc.DESIGN_UNITS))
OBJECTIVE_HEADER = ("f1 [m/s^2]", "f2 [m]", "f3 [m]")
EXTREMES_HEADER = ("point", "role", *DESIGN_HEADER, *OBJECTIVE_HEADER)


def knee_index(F: NDArray[np.float64]) -> int:
    """Index of the compromise design: min equal-weight ASF on the self-normalised front."""
    ideal, nadir = F.min(axis=0), F.max(axis=0)
    span = np.where(nadir > ideal, nadir - ideal, 1.0)
    nF = (F - ideal) / span
    return int(np.argmin(ASF().do(nF, np.full(F.shape[1], 1.0 / F.shape[1]))))


def extreme_points(X: NDArray[np.float64], F: NDArray[np.float64]) -> list[dict[str, Any]]:
    """Rows A-D of Table 3 plus the knee K: dicts with point, role, index, x, f."""
    picks = [
        ("A", "min-f1", int(np.argmin(F[:, 0]))),
        ("B", "min-f2", int(np.argmin(F[:, 1]))),
        ("C", "min-f1 (f1-f3 plane)", int(np.argmin(F[:, 0]))),
        ("D", "min-f3", int(np.argmin(F[:, 2]))),
        ("K", "knee", knee_index(F)),
    ]
    return [{"point": p, "role": r, "index": i, "x": X[i].copy(), "f": F[i].copy()} for p, r, i in picks]


def run_in_effect(settings: StudySettings, extremes: list[dict[str, Any]]) -> dict[str, Any]:
    """What the start-up transient does to the extremes: f(run-in) / f(no run-in) - 1 per objective.

    The run-in is the study's ``run_in``, or :data:`PROBE_RUN_IN` if it ran from rest
    (the paper's start); both runs see the same road samples from x = 0 on.
    """
    env = design_env(settings.env)
    run_in = float(settings.run_in) or PROBE_RUN_IN
    X = np.array([e["x"] for e in extremes], dtype=np.float64)
    f0 = hc.evaluate_designs(X, env.road, settings.speed, settings.dt, env.params)
    f1 = hc.evaluate_designs(X, env.road, settings.speed, settings.dt, env.params, run_in=run_in)
    rel = f1 / f0 - 1.0
    worst = np.abs(rel).argmax(axis=0)
    return {"run_in": run_in, "probe": not settings.run_in, "points": [e["point"] for e in extremes],
            "relative": rel.tolist(), "worst": [float(rel[worst[j], j]) for j in range(3)]}  # fmt: skip


def _run_in_row(effect: dict[str, Any]) -> str:
    """The report's row: the study's run-in and how much the start-up transient moves the extremes."""
    worst = ", ".join(f"f{j + 1} {100 * v:+.2f} %" for j, v in enumerate(effect["worst"]))
    what = (f"0 m (the paper's start at rest). Effect of a {effect['run_in']:g} m run-in (`--run-in`)"
            if effect["probe"] else f"{effect['run_in']:g} m (`--run-in`, over the road's lead-in before x = 0). Its effect")
    return f"| run-in | {what} on the extremes {'/'.join(effect['points'])}, f(run-in) / f(from rest) - 1, largest per objective: {worst} |"


def write_outputs(run: StudyRun, out: Path, *, figures: bool = True) -> dict[str, Any]:
    """Write every output of a finished ``run`` into ``out``; returns ``result.json``'s dict.

    All files are rendered in memory first and replace the previous outputs as one set
    (``write_file_set``): a failure, e.g. a full disk, leaves the previous set complete.
    """
    from .figures import FIGURE_NAMES

    settings = run.settings
    X, F = run.front()
    extremes = extreme_points(X, F)
    env = design_env(settings.env)
    road: hc.Road = env.road
    paper_X = np.array([hc.PAPER_DESIGNS[k] for k in "ABCD"])
    paper_F_ours = np.asarray(env.evaluate(paper_X), dtype=np.float64)
    result = _result(run, F, extremes, paper_F_ours)
    result["run_in_effect"] = run_in_effect(settings, extremes)
    files = {
        "front.csv": csv_text((*DESIGN_HEADER, *OBJECTIVE_HEADER), np.hstack([X, F]).tolist()),
        "hypervolume.csv": csv_text(HV_COLUMNS, run.recorder.rows),
        "extremes.csv": csv_text(EXTREMES_HEADER, [(e["point"], e["role"], *e["x"].tolist(), *e["f"].tolist())
                                                   for e in extremes]),  # fmt: skip
        "road.csv": profile_text(road.x_nodes.tolist(), road.y_nodes.tolist()),
        "result.json": json.dumps(result, indent=2, sort_keys=True) + "\n",
    }
    pngs: dict[str, bytes] = {}
    if figures:
        from .figures import render_figures

        sim = hc.simulate(extremes[0]["x"], road, settings.speed, settings.dt, env.params, run_in=settings.run_in)
        pngs = render_figures(
            road_inputs=sim.road_inputs, sim=sim, front_F=F, extremes=extremes, hv_rows=run.recorder.rows,
            title=f"classes {'->'.join(settings.road_classes)}, {settings.segment_length:g} m each, "
            f"road seed {settings.road_seed}",
            paper_F=paper_F_ours,
        )  # fmt: skip
    files["report.md"] = _report_markdown(run, extremes, paper_F_ours, result, list(pngs))
    write_file_set(out, {**{k: v.encode() for k, v in files.items()}, **pngs}, remove=FIGURE_NAMES)
    return result


def _result(run: StudyRun, F: NDArray[np.float64], extremes: list[dict[str, Any]],
            paper_F_ours: NDArray[np.float64]) -> dict[str, Any]:  # fmt: skip
    """``result.json``: the machine-readable summary of a finished study."""
    last = run.recorder.rows[-1]
    return {
        "settings": run.settings.to_dict(),
        "generations_completed": run.generation,
        "evaluations": int(last[1]),
        "hypervolume": float(last[2]),
        "hypervolume_population": float(last[3]),
        "front_size": int(len(F)),
        "hv_scale": run.recorder.scale.tolist(),
        "hv_reference": HV_REFERENCE,
        "extremes": {e["point"]: {"role": e["role"], "x": e["x"].tolist(), "f": e["f"].tolist()} for e in extremes},
        "paper_designs_on_this_road": {k: paper_F_ours[i].tolist() for i, k in enumerate("ABCD")},
        "timings_this_session": run.timings,
    }


def _fmt(v: float, digits: int = 4) -> str:
    return f"{v:.{digits}g}"


def _report_markdown(
    run: StudyRun,
    extremes: list[dict[str, Any]],
    paper_F_ours: NDArray[np.float64],
    result: dict[str, Any],
    fig_names: list[str],
) -> str:
    s: StudySettings = run.settings
    t = run.timings
    lines = [
        f"# NSGA-II study: seed {s.seed}, {s.pop_size} x {s.generations} generations",
        "",
        "Reproduction of section 5 of Fossati & Miguel with pymoo "
        f"(NSGA2, SBX(prob={CROSSOVER_PROB}, eta=15 default), PM(prob=1.0, prob_var={MUTATION_PROB_VAR}, "
        "eta=20 default); NOTES item 6).",
        "",
        "| setting | value |",
        "|---|---|",
        f"| population x generations | {s.pop_size} x {s.generations} ({result['evaluations']:,} evaluations) |",
        f"| road | ISO 8608 classes {'->'.join(s.road_classes)}, {s.segment_length:g} m each, seed {s.road_seed} "
        "(NOTES item 5) |",
        f"| speed, time step | {s.speed:g} m/s, dt = {s.dt:g} s |",
        _run_in_row(result["run_in_effect"]),
        f"| NSGA-II seed | {s.seed} |",
        f"| final hypervolume (archive / population) | {result['hypervolume']:.6f} / "
        f"{result['hypervolume_population']:.6f} |",
        f"| HV units | f / f(DEFAULT_DESIGN) = f / [{', '.join(_fmt(v) for v in run.recorder.scale)}], "
        f"reference point ({HV_REFERENCE:g}, {HV_REFERENCE:g}, {HV_REFERENCE:g}) |",
        f"| final front | {result['front_size']} non-dominated designs |",
    ]
    if t.get("generations_run"):
        lines.append(
            f"| wall time of this session's loop | {t['loop_seconds']:.1f} s for {t['generations_run']:.0f} generations "
            f"({t['ms_per_generation']:.1f} ms/gen: evaluation {t['evaluation_ms_per_generation']:.1f}, "
            f"hypervolume {t['recorder_ms_per_generation']:.1f}, pymoo {t['pymoo_ms_per_generation']:.1f}) |"
        )
    lines += ["", paper_comparison_markdown(s, extremes, paper_F_ours), ""]
    if fig_names:
        lines += ["## Figures", ""]
        lines += [f"![{n}]({n})" for n in fig_names]
        lines.append("")
    return "\n".join(lines)


SEEDS_HEADER = ("seed", "hypervolume", "hypervolume_population", "front_size", "evaluations",
                "min_f1 [m/s^2]", "min_f2 [m]", "min_f3 [m]")  # fmt: skip


def write_seeds_summary(out: Path, seeds: list[int], results: list[dict[str, Any]]) -> dict[str, Any]:
    """``seeds.csv`` (one row per seed) and ``summary.md``/``summary.json`` for ``--seeds``.

    The 95 % confidence interval of the mean final hypervolume is Student's t
    interval over the seeds (``scipy.stats.t``), which assumes the final hypervolumes
    of independent seeds are roughly normal; with one seed it is undefined (NaN).
    """
    from scipy import stats

    out = Path(out)
    rows = []
    for s, r in zip(seeds, results):
        lo = [min(e["f"][j] for e in r["extremes"].values()) for j in range(3)]
        rows.append((s, r["hypervolume"], r["hypervolume_population"], r["front_size"], r["evaluations"], *lo))
    write_csv(out / "seeds.csv", SEEDS_HEADER, rows)
    hv = np.array([r[1] for r in rows], dtype=np.float64)
    n = hv.size
    mean = float(hv.mean())
    std = float(hv.std(ddof=1)) if n > 1 else float("nan")
    if n > 1 and std > 0:
        lo_ci, hi_ci = stats.t.interval(0.95, n - 1, loc=mean, scale=std / np.sqrt(n))
    elif n > 1:
        lo_ci = hi_ci = mean
    else:
        lo_ci = hi_ci = float("nan")
    summary = {"seeds": seeds, "n": n, "hypervolume_mean": mean, "hypervolume_std": std,
               "hypervolume_ci95": [float(lo_ci), float(hi_ci)], "ci_method": "Student t, 95 %, n-1 dof"}  # fmt: skip
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    md = [
        f"# NSGA-II across {n} seed(s)",
        "",
        f"Final hypervolume (the never-decreasing archive hypervolume, column hv; units in each seed's report.md): "
        f"mean **{mean:.6f}**, standard deviation {std:.2g}, 95 % CI [{lo_ci:.6f}, {hi_ci:.6f}] "
        f"(Student t, {max(n - 1, 0)} degrees of freedom).",
        "",
        "| seed | hypervolume | hv (population) | front size | min f1 [m/s^2] | min f2 [m] | min f3 [m] |",
        "|---|---|---|---|---|---|---|",
    ]
    md += [f"| {r[0]} | {r[1]:.6f} | {r[2]:.6f} | {r[3]} | {r[5]:.4f} | {r[6]:.5f} | {r[7]:.5f} |" for r in rows]
    md += ["", "Each seed's outputs are in `seed-<s>/`."]
    atomic_write_text(out / "summary.md", "\n".join(md) + "\n")
    return summary
