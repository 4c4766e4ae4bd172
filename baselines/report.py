"""Leaderboard scoring and rendering: IQM scores with stratified-bootstrap CIs, Markdown, CSV, JSON, plots.

Scores.  For every episode (scenario, seed) each RMS metric of a policy is divided
by the reference passive car's on the same road and seed (lower is better, 1 =
passive). A policy's score for a metric is the interquartile mean (IQM, Agarwal
et al. 2021) of those ratios over the suite's episodes -- and, for a learned
policy trained with several seeds, over all of them -- with a 95 % stratified
bootstrap CI (:mod:`baselines.stats`: scenarios are strata, training seeds are
resampled too; fixed seed, so a leaderboard is reproducible). The headline
``score`` is the IQM of the per-episode mean of the three paper objectives'
ratios, f1 (seat acceleration), f2 and f3 (front and rear tire deflection), eqs.
(22)-(24): comfort and road holding weighed equally. Counts (travel-limit hits,
tire lift-offs), the actuator power, the force RMS and the chatter (step-to-step
force change RMS / force RMS) are reported as plain means per episode.

Everything here renders into memory; :mod:`baselines.leaderboard` writes the files.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .stats import iqm, probability_of_improvement, stratified_ci

__all__ = ["ABSOLUTE", "EVENT_METRICS", "PAPER", "RATIO_METRICS", "EpisodeResult", "PolicyRow", "aggregate", "iqm", "paper_ratio",
           "render"]

#: Metrics scored as a ratio to passive, with units.
RATIO_METRICS: dict[str, str] = {
    "seat_acc_rms": "m/s^2",
    "seat_acc_wk_rms": "m/s^2",
    "tire_defl_front_rms": "m",
    "tire_defl_rear_rms": "m",
    "travel_front_rms": "m",
    "travel_rear_rms": "m",
}
#: Metrics reported as plain means per episode, with units.
ABSOLUTE: dict[str, str] = {
    "travel_limit_hits": "samples",
    "tire_liftoffs": "samples",
    "actuator_power_mean": "W",
    "force_rms": "N",
    "force_step_rms": "N",
    "chatter": "-",
}
#: What a road event does, reported (means over the event scenarios' episodes) when a
#: suite has scenarios with ``road_events``: ISO 2631-1 VDV and MTVV (Wk) and peaks.
EVENT_METRICS: dict[str, str] = {
    "seat_acc_vdv": "m/s^1.75",
    "seat_acc_mtvv": "m/s^2",
    "seat_acc_peak": "m/s^2",
    "travel_peak": "m",
}
#: The paper's objectives f1-f3 (eqs. 22-24), equally weighted in the headline score.
PAPER = ("seat_acc_rms", "tire_defl_front_rms", "tire_defl_rear_rms")


@dataclass(frozen=True)
class EpisodeResult:
    """The measured outcome of one policy on one (scenario, seed)."""

    policy: str
    scenario: str
    seed: int
    split: str
    metrics: Mapping[str, float]
    n_steps: int
    trace: Mapping[str, Any] | None = None  # time histories (trace scenario only)
    train_seed: int | None = None  # a learned policy's training seed (seed groups)
    timing: Mapping[str, float] | None = None  # a controller's own timing (MPC solve times): not deterministic

    @property
    def key(self) -> tuple[str, int]:
        return (self.scenario, self.seed)


@dataclass(frozen=True)
class PolicyRow:
    """One policy's aggregate over one split."""

    policy: str
    privileged: bool
    description: str
    n_episodes: int  # episodes x training seeds
    scores: Mapping[str, tuple[float, float, float]]  # metric -> (IQM, CI low, CI high)
    means: Mapping[str, float]  # metric -> plain mean over episodes (SI units)
    skipped: Sequence[str] = field(default_factory=tuple)  # scenarios the policy cannot drive
    train_seeds: Sequence[int] = field(default_factory=tuple)
    timing: Mapping[str, float] = field(default_factory=dict)
    by_actuator: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)  # mode -> score, CI
    event_means: Mapping[str, float] = field(default_factory=dict)  # EVENT_METRICS over the event scenarios


def paper_ratio(metrics: Mapping[str, float], reference: Mapping[str, float]) -> float:
    """An episode's score: the mean of its f1, f2, f3 ratios to the passive car's on the same road."""
    return float(np.mean([metrics[m] / reference[m] for m in PAPER]))


def _ratio(metrics: Mapping[str, float], reference: Mapping[str, float], m: str) -> float:
    return metrics[m] / reference[m] if reference[m] > 0 else 1.0


def episode_table(results: Sequence[EpisodeResult], policy: str, split: str
                  ) -> tuple[list[tuple[str, int]], list[int | None], dict[tuple[int | None, tuple[str, int]], Mapping[str, float]]]:  # fmt: skip
    """A policy's measured episodes: the (scenario, seed) keys every training seed drove, its seeds, metrics."""
    eps = [r for r in results if r.policy == policy and r.split == split and r.metrics]
    seeds = sorted({r.train_seed for r in eps}, key=lambda s: -1 if s is None else s)
    by = {(r.train_seed, r.key): r.metrics for r in eps}
    keys = sorted(set.intersection(*[{k for (s, k) in by if s == g} for g in seeds])) if seeds else []
    return keys, seeds, by


def ratio_arrays(results: Sequence[EpisodeResult], reference: Mapping[tuple[str, int], Mapping[str, float]],
                 policy: str, split: str) -> tuple[dict[str, np.ndarray], list[str], list[int | None]]:  # fmt: skip
    """{"score" and every ratio metric: (n_train_seeds, n_episodes)}, the episodes' scenarios, the seeds."""
    keys, seeds, by = episode_table(results, policy, split)
    out = {"score": np.array([[paper_ratio(by[(s, k)], reference[k]) for k in keys] for s in seeds])}
    for m in RATIO_METRICS:
        out[m] = np.array([[_ratio(by[(s, k)], reference[k], m) for k in keys] for s in seeds])
    return out, [k[0] for k in keys], seeds


def _timing(results: Sequence[EpisodeResult]) -> dict[str, float]:
    """Step-weighted means (solve CPU time, wall time [ms], iterations), the largest per-episode p95 and max."""
    t = [r.timing for r in results if r.timing]
    if not t:
        return {}
    steps = np.array([x["steps"] for x in t])
    out = {k: float(np.sum(np.array([x[k] for x in t]) * steps) / steps.sum())
           for k in ("solve_ms_mean", "wall_ms_mean", "iterations_mean")}  # fmt: skip
    return {**out, "solve_ms_p95": float(max(x["solve_ms_p95"] for x in t)),
            "solve_ms_max": float(max(x["solve_ms_max"] for x in t)), "steps": float(steps.sum()),
            "fallbacks": float(sum(x["fallbacks"] for x in t))}  # fmt: skip


def aggregate(results: Sequence[EpisodeResult], reference: Sequence[EpisodeResult],
              controllers: Mapping[str, Any], split: str,
              actuators: Mapping[str, str] | None = None,
              event_scenarios: Collection[str] = ()) -> list[PolicyRow]:  # fmt: skip
    """Per-policy rows for one split, in the order of ``controllers``.

    ``actuators`` (scenario -> actuator mode) adds the score over each mode's scenarios;
    ``event_scenarios`` the means of :data:`EVENT_METRICS` over those scenarios' episodes.
    """
    ref = {r.key: r.metrics for r in reference if r.split == split}
    rows = []
    for name, ctrl in controllers.items():
        mine = [r for r in results if r.policy == name and r.split == split]
        skipped = sorted({r.scenario for r in mine if not r.metrics})
        ratios, strata, seeds = ratio_arrays(results, ref, name, split)
        measured = [r for r in mine if r.metrics]
        scores: dict[str, tuple[float, float, float]] = {}
        means: dict[str, float] = {}
        event_means: dict[str, float] = {}
        by_mode: dict[str, tuple[float, float, float]] = {}
        if measured:
            for m in ("score", *RATIO_METRICS):
                scores[m] = stratified_ci(ratios[m], strata)
            for m in (*RATIO_METRICS, *ABSOLUTE):
                means[m] = float(np.mean([r.metrics[m] for r in measured]))
            events = [r for r in measured if r.scenario in event_scenarios]
            event_means = {m: float(np.mean([r.metrics[m] for r in events])) for m in EVENT_METRICS} if events else {}
            for mode in sorted(set((actuators or {}).values())):
                cols = np.array([(actuators or {}).get(sc) == mode for sc in strata], dtype=bool)
                if cols.any():
                    by_mode[mode] = stratified_ci(ratios["score"][:, cols], np.asarray(strata)[cols])
        rows.append(PolicyRow(policy=name, privileged=bool(getattr(ctrl, "privileged", False)),
                              description=str(getattr(ctrl, "description", "")), n_episodes=len(measured),
                              scores=scores, means=means, skipped=tuple(skipped),
                              train_seeds=tuple(s for s in seeds if s is not None), timing=_timing(mine),
                              by_actuator=by_mode, event_means=event_means))  # fmt: skip
    return rows


def improvements(results: Sequence[EpisodeResult], reference: Sequence[EpisodeResult], policies: Sequence[str],
                 split: str) -> list[dict[str, Any]]:  # fmt: skip
    """P(X < Y) of the headline score for every ordered pair of policies, on the episodes both drove."""
    ref = {r.key: r.metrics for r in reference if r.split == split}
    tables = {p: episode_table(results, p, split) for p in policies}
    rows = []
    for x in policies:
        for y in policies:
            if x == y or not tables[x][0] or not tables[y][0]:
                continue
            keys = sorted(set(tables[x][0]) & set(tables[y][0]))
            if not keys:
                continue
            vx = np.array([[paper_ratio(tables[x][2][(s, k)], ref[k]) for k in keys] for s in tables[x][1]])
            vy = np.array([[paper_ratio(tables[y][2][(s, k)], ref[k]) for k in keys] for s in tables[y][1]])
            strata = [k[0] for k in keys]
            p, lo, hi = probability_of_improvement(vx, vy, strata)
            rows.append({"split": split, "policy": x, "other": y, "n_scenarios": len(set(strata)),
                         "n_episodes": len(keys), "p_improvement": p, "ci_low": lo, "ci_high": hi})  # fmt: skip
    return rows


# ---------------------------------------------------------------- rendering


def _label(row: PolicyRow) -> str:
    return f"{row.policy} (privileged)" if row.privileged else row.policy


def _fmt_ci(s: tuple[float, float, float] | None) -> str:
    if s is None:
        return "n/a"
    return f"{s[0]:.3f} [{s[1]:.3f}, {s[2]:.3f}]"


_MD_HEAD = ("| policy | episodes | score [95 % CI] | active | semi-active | seat acc | seat acc Wk | tire defl f "
            "| tire defl r | travel f | travel r | seat acc RMS [m/s²] | limit hits | lift-offs | power [W] "
            "| force RMS [N] | chatter |")


def _md_table(rows: Sequence[PolicyRow]) -> list[str]:
    lines = [_MD_HEAD, "|" + "---|" * (_MD_HEAD.count(" | ") + 1)]
    for r in sorted(rows, key=lambda r: r.scores.get("score", (np.inf,))[0]):
        s, m = r.scores, r.means
        seeds = f" × {len(r.train_seeds)} seeds" if len(r.train_seeds) > 1 else ""
        if not r.n_episodes:
            lines.append(f"| {_label(r)} | 0 | n/a |" + " |" * 14)
            continue
        modes = " | ".join(f"{r.by_actuator[k][0]:.3f}" if k in r.by_actuator else "–" for k in ("active", "semi_active"))
        lines.append(
            f"| {_label(r)} | {r.n_episodes // max(len(r.train_seeds), 1)}{seeds} | {_fmt_ci(s['score'])} | {modes} "
            f"| {s['seat_acc_rms'][0]:.3f} | {s['seat_acc_wk_rms'][0]:.3f} | {s['tire_defl_front_rms'][0]:.3f} "
            f"| {s['tire_defl_rear_rms'][0]:.3f} | {s['travel_front_rms'][0]:.3f} | {s['travel_rear_rms'][0]:.3f} "
            f"| {m['seat_acc_rms']:.4f} | {m['travel_limit_hits']:.1f} | {m['tire_liftoffs']:.1f} "
            f"| {m['actuator_power_mean']:.1f} | {m['force_rms']:.0f} | {m['chatter']:.3f} |"
        )
    return lines


def _csv(rows_by_split: Mapping[str, Sequence[PolicyRow]]) -> str:
    public = rows_by_split["public"]
    fields = ["policy", "privileged", "train_seeds", "n_episodes", "score", "score_ci_low", "score_ci_high"]
    modes = sorted({k for r in public for k in r.by_actuator})
    for mode in modes:
        fields += [f"score_{mode}", f"score_{mode}_ci_low", f"score_{mode}_ci_high"]
    for m in RATIO_METRICS:
        fields += [m, f"{m}_score", f"{m}_score_ci_low", f"{m}_score_ci_high"]
    fields += list(ABSOLUTE)
    with_events = any(r.event_means for r in public)
    if with_events:
        fields += [f"events_{m}" for m in EVENT_METRICS]
    if "held_out" in rows_by_split:
        fields += ["held_out_n_episodes", "held_out_score", "held_out_score_ci_low", "held_out_score_ci_high",
                   "held_out_seat_acc_rms", "held_out_travel_limit_hits", "held_out_chatter"]  # fmt: skip
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    w.writeheader()
    held = {r.policy: r for r in rows_by_split.get("held_out", [])}
    for r in public:
        row: dict[str, Any] = {"policy": r.policy, "privileged": r.privileged, "n_episodes": r.n_episodes,
                               "train_seeds": " ".join(map(str, r.train_seeds))}  # fmt: skip
        if r.n_episodes:
            row.update(score=r.scores["score"][0], score_ci_low=r.scores["score"][1],
                       score_ci_high=r.scores["score"][2])  # fmt: skip
            for mode, v in r.by_actuator.items():
                row[f"score_{mode}"], row[f"score_{mode}_ci_low"], row[f"score_{mode}_ci_high"] = v
            for m in RATIO_METRICS:
                row[m] = r.means[m]
                row[f"{m}_score"], row[f"{m}_score_ci_low"], row[f"{m}_score_ci_high"] = r.scores[m]
            for m in ABSOLUTE:
                row[m] = r.means[m]
            for m, mean in r.event_means.items():
                row[f"events_{m}"] = mean
        h = held.get(r.policy)
        if h is not None:
            row["held_out_n_episodes"] = h.n_episodes
            if h.n_episodes:
                row["held_out_score"], row["held_out_score_ci_low"], row["held_out_score_ci_high"] = h.scores["score"]
                row["held_out_seat_acc_rms"] = h.means["seat_acc_rms"]
                row["held_out_travel_limit_hits"] = h.means["travel_limit_hits"]
                row["held_out_chatter"] = h.means["chatter"]
        w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    return buf.getvalue()


def _improvement_csv(rows: Sequence[Mapping[str, Any]]) -> str:
    fields = ["split", "policy", "other", "n_scenarios", "n_episodes", "p_improvement", "ci_low", "ci_high"]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()})
    return buf.getvalue()


def _md_events(rows: Sequence[PolicyRow]) -> list[str]:
    """The road events' effect (ISO 2631-1): means over the scenarios with ``road_events``."""
    rows = sorted((r for r in rows if r.event_means), key=lambda r: r.event_means["seat_acc_vdv"])
    if not rows:
        return []
    lines = ["Road events (bumps, potholes, kerbs): means per episode over the scenarios that have them. "
             "VDV and MTVV of the Wk-weighted seat acceleration (ISO 2631-1), peak seat acceleration and "
             "peak suspension travel (either axle), from the control-interval samples.", "",
             "| policy | VDV [m/s^1.75] | MTVV [m/s²] | peak seat acc [m/s²] | peak travel [mm] |",
             "|---|---|---|---|---|"]  # fmt: skip
    for r in rows:
        e = r.event_means
        lines.append(f"| {_label(r)} | {e['seat_acc_vdv']:.3f} | {e['seat_acc_mtvv']:.3f} | {e['seat_acc_peak']:.2f} "
                     f"| {1000.0 * e['travel_peak']:.1f} |")  # fmt: skip
    return lines + [""]


def _md_timing(rows: Sequence[PolicyRow]) -> list[str]:
    timed = [r for r in rows if r.timing]
    if not timed:
        return []
    lines = ["Solve time per control step (CPU time of the solving thread on this machine, so it varies from "
             "run to run): " + "; ".join(
                 f"{r.policy}: mean {r.timing['solve_ms_mean']:.2f} ms (wall {r.timing['wall_ms_mean']:.2f} ms), "
                 f"worst episode p95 {r.timing['solve_ms_p95']:.2f} ms, max {r.timing['solve_ms_max']:.1f} ms, "
                 f"{r.timing['iterations_mean']:.0f} OSQP iterations on average, {int(r.timing['fallbacks'])} "
                 f"fallbacks in {int(r.timing['steps'])} steps" for r in timed), ""]  # fmt: skip
    return lines


def _markdown(meta: Mapping[str, Any], rows_by_split: Mapping[str, Sequence[PolicyRow]],
              per_scenario: Mapping[str, Mapping[str, float]]) -> str:  # fmt: skip
    lines = [f"# Leaderboard: suite `{meta['suite']}` v{meta['suite_version']}", "",
             f"halfcar_env {meta['package_version']}; {meta['n_scenarios']} scenarios; reference: "
             f"passive (default design). Scores are ratios to passive on the same road and seed "
             f"(lower is better): IQM over episodes [95 % stratified bootstrap CI: scenarios are strata; a "
             f"learned policy's training seeds are resampled too]. `score` = mean of the f1, f2, "
             f"f3 ratios (seat acceleration, front and rear tire deflection). Privileged policies read "
             f"the full state and the road.", ""]  # fmt: skip
    for split, rows in rows_by_split.items():
        title = "Public seeds" if split == "public" else "Held-out seeds (reported separately)"
        lines += [f"## {title}", "", "Score: over all scenarios the policy drove, then over the active and the "
                  "semi-active ones. Seat acc to travel r: IQM ratio to passive. Seat acc RMS, limit hits "
                  "(samples), lift-offs (samples), power, force RMS and chatter (step-to-step force change RMS / "
                  "force RMS): means per episode. Episodes × training seeds for learned policies.", ""]
        lines += _md_table(rows) + [""] + _md_events(rows) + _md_timing(rows)
        skipped = [f"{r.policy}: {', '.join(r.skipped)}" for r in rows if r.skipped]
        if skipped:
            lines += ["Not run (the scenario's actuator, observation or env settings are not the "
                      "policy's): " + "; ".join(skipped), ""]  # fmt: skip
    scen = list(next(iter(per_scenario.values()), {}).keys())
    if scen:
        lines += ["## Score by scenario (public seeds, IQM)", "",
                  "| policy | " + " | ".join(scen) + " |", "|" + "|".join(["---"] * (len(scen) + 1)) + "|"]
        for pol, vals in per_scenario.items():
            lines.append(f"| {pol} | " + " | ".join("n/a" if np.isnan(vals[s]) else f"{vals[s]:.3f}"
                                                    for s in scen) + " |")  # fmt: skip
        lines.append("")
    lines += ["Files: `scores.png` (scores with CIs), `profiles.png` (performance profiles), `improvement.csv` "
              "(probability of improvement between policies), `psd.png` (seat-acceleration PSD against passive), "
              "`traces.png` (time traces on the trace scenario).", ""]  # fmt: skip
    return "\n".join(lines)


def _per_scenario(results: Sequence[EpisodeResult], reference: Sequence[EpisodeResult],
                  policies: Sequence[str], scenarios: Sequence[str]) -> dict[str, dict[str, float]]:  # fmt: skip
    ref = {r.key: r.metrics for r in reference if r.split == "public"}
    out: dict[str, dict[str, float]] = {}
    for pol in policies:
        out[pol] = {}
        for sc in scenarios:
            v = [paper_ratio(r.metrics, ref[r.key])
                 for r in results if r.policy == pol and r.scenario == sc and r.split == "public" and r.metrics]
            out[pol][sc] = float(iqm(np.array(v))) if v else float("nan")
    return out


def _json(meta: Mapping[str, Any], rows_by_split: Mapping[str, Sequence[PolicyRow]],
          results: Sequence[EpisodeResult]) -> bytes:  # fmt: skip
    doc = {
        **meta,
        "splits": {sp: [{"policy": r.policy, "privileged": r.privileged, "description": r.description,
                         "n_episodes": r.n_episodes, "train_seeds": list(r.train_seeds),
                         "skipped_scenarios": list(r.skipped),
                         "scores": {k: {"iqm": v[0], "ci_low": v[1], "ci_high": v[2]} for k, v in r.scores.items()},
                         "score_by_actuator": {k: {"iqm": v[0], "ci_low": v[1], "ci_high": v[2]}
                                               for k, v in r.by_actuator.items()},
                         "means": dict(r.means), **({"event_means": dict(r.event_means)} if r.event_means else {}),
                         **({"timing_ms": dict(r.timing)} if r.timing else {})}
                        for r in rows]
                   for sp, rows in rows_by_split.items()},  # fmt: skip
        "units": {**RATIO_METRICS, **ABSOLUTE, **EVENT_METRICS},
        "episodes": [{"policy": r.policy, "scenario": r.scenario, "seed": r.seed, "split": r.split,
                      **({"train_seed": r.train_seed} if r.train_seed is not None else {}),
                      "n_steps": r.n_steps, "metrics": dict(r.metrics)} for r in results],  # fmt: skip
    }
    return (json.dumps(doc, indent=1, allow_nan=True) + "\n").encode()


def render(meta: Mapping[str, Any], results: Sequence[EpisodeResult], reference: Sequence[EpisodeResult],
           controllers: Mapping[str, Any], scenarios: Sequence[str], splits: Sequence[str],
           trace_name: str, plots: bool = True) -> dict[str, bytes]:  # fmt: skip
    """All leaderboard files as {file name: bytes}."""
    actuators = {str(sc["name"]): str(sc.get("actuator", "active")) for sc in meta.get("scenarios", [])}
    events = {str(sc["name"]) for sc in meta.get("scenarios", []) if sc.get("road_events")}
    rows_by_split = {sp: aggregate(results, reference, controllers, sp, actuators, events) for sp in splits}
    per_scen = _per_scenario(results, reference, list(controllers), scenarios)
    improve = [row for sp in splits for row in improvements(results, reference, list(controllers), sp)]
    files = {
        "leaderboard.md": _markdown(meta, rows_by_split, per_scen).encode(),
        "leaderboard.csv": _csv(rows_by_split).encode(),
        "leaderboard.json": _json(meta, rows_by_split, results),
        "improvement.csv": _improvement_csv(improve).encode(),
    }
    traces = [r for r in results if r.trace is not None]
    if plots and traces:
        from .plots import render_plots

        split = "public" if "public" in splits else splits[0]
        ref = {r.key: r.metrics for r in reference if r.split == split}
        profiles = {p: ratio_arrays(results, ref, p, split)[:2] for p in controllers}
        files.update(render_plots(rows_by_split[split], traces, profiles, trace_name, actuators))
    return files
