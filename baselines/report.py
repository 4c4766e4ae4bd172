"""Leaderboard scoring and rendering: IQM scores with bootstrap CIs, Markdown, CSV, JSON, plots.

Scores.  For every episode (scenario, seed) each RMS metric of a policy is divided
by the reference passive car's on the same road and seed (lower is better, 1 =
passive). A policy's score for a metric is the interquartile mean (IQM, Agarwal
et al. 2021) of those ratios over the suite's episodes, with a 95 % percentile
bootstrap confidence interval (``scipy.stats.bootstrap``, fixed seed so a
leaderboard is reproducible). The headline ``score`` is the IQM of the per-episode
mean of the three paper objectives' ratios, f1 (seat acceleration), f2 and f3
(front and rear tire deflection), eqs. (22)-(24): comfort and road holding weighed
equally. Counts (travel-limit hits, tire lift-offs) and the actuator power are
reported as plain means because the passive car's are often zero.

Everything here renders into memory; :mod:`baselines.leaderboard` writes the files.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.signal
import scipy.stats

__all__ = ["ABSOLUTE", "RATIO_METRICS", "EpisodeResult", "PolicyRow", "aggregate", "iqm", "render"]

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
}
_PAPER = ("seat_acc_rms", "tire_defl_front_rms", "tire_defl_rear_rms")
_BOOT_SEED = 20240605  # fixed: identical inputs give identical CIs


@dataclass(frozen=True)
class EpisodeResult:
    """The measured outcome of one policy on one (scenario, seed)."""

    policy: str
    scenario: str
    seed: int
    split: str
    metrics: Mapping[str, float]
    n_steps: int
    trace: Mapping[str, Any] | None = None  # time histories (trace episode only)

    @property
    def key(self) -> tuple[str, int]:
        return (self.scenario, self.seed)


@dataclass(frozen=True)
class PolicyRow:
    """One policy's aggregate over one split."""

    policy: str
    privileged: bool
    description: str
    n_episodes: int
    scores: Mapping[str, tuple[float, float, float]]  # metric -> (IQM, CI low, CI high)
    means: Mapping[str, float]  # metric -> plain mean over episodes (SI units)
    skipped: Sequence[str] = field(default_factory=tuple)  # scenarios the policy cannot drive


def iqm(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """Interquartile mean: the mean of the middle 50 % (``trim_mean(x, 0.25)``)."""
    return scipy.stats.trim_mean(x, 0.25, axis=axis)


def _ci(x: np.ndarray) -> tuple[float, float, float]:
    x = np.asarray(x, dtype=np.float64)
    point = float(iqm(x))
    if x.size < 2 or np.ptp(x) == 0.0:
        return point, point, point  # a bootstrap of a constant sample is degenerate
    res = scipy.stats.bootstrap((x,), iqm, n_resamples=2000, confidence_level=0.95, method="percentile",
                                vectorized=True, rng=np.random.default_rng(_BOOT_SEED))  # fmt: skip
    return point, float(res.confidence_interval.low), float(res.confidence_interval.high)


def aggregate(results: Sequence[EpisodeResult], reference: Sequence[EpisodeResult],
              controllers: Mapping[str, Any], split: str) -> list[PolicyRow]:  # fmt: skip
    """Per-policy rows for one split, in the order of ``controllers``."""
    ref = {r.key: r.metrics for r in reference if r.split == split}
    rows = []
    for name, ctrl in controllers.items():
        eps = sorted((r for r in results if r.policy == name and r.split == split), key=lambda r: r.key)
        eps = [r for r in eps if r.metrics]
        skipped = sorted({r.scenario for r in results if r.policy == name and r.split == split and not r.metrics})
        scores: dict[str, tuple[float, float, float]] = {}
        means: dict[str, float] = {}
        if eps:
            ratios = {m: np.array([r.metrics[m] / ref[r.key][m] if ref[r.key][m] > 0 else 1.0 for r in eps])
                      for m in RATIO_METRICS}  # fmt: skip
            scores["score"] = _ci(np.mean([ratios[m] for m in _PAPER], axis=0))
            for m in RATIO_METRICS:
                scores[m] = _ci(ratios[m])
            for m in (*RATIO_METRICS, *ABSOLUTE):
                means[m] = float(np.mean([r.metrics[m] for r in eps]))
        rows.append(PolicyRow(policy=name, privileged=bool(getattr(ctrl, "privileged", False)),
                              description=str(getattr(ctrl, "description", "")), n_episodes=len(eps),
                              scores=scores, means=means, skipped=tuple(skipped)))  # fmt: skip
    return rows


# ---------------------------------------------------------------- rendering


def _label(row: PolicyRow) -> str:
    return f"{row.policy} (privileged)" if row.privileged else row.policy


def _fmt_ci(s: tuple[float, float, float] | None) -> str:
    if s is None:
        return "n/a"
    return f"{s[0]:.3f} [{s[1]:.3f}, {s[2]:.3f}]"


def _md_table(rows: Sequence[PolicyRow]) -> list[str]:
    head = ("| policy | episodes | score [95 % CI] | seat acc | seat acc Wk | tire defl f | tire defl r "
            "| travel f | seat acc RMS [m/s²] | limit hits | lift-offs | power [W] |")  # fmt: skip
    lines = [head, "|" + "|".join(["---"] * 12) + "|"]
    for r in sorted(rows, key=lambda r: r.scores.get("score", (np.inf,))[0]):
        s, m = r.scores, r.means
        if not r.n_episodes:
            lines.append(f"| {_label(r)} | 0 | n/a |" + " |" * 9)
            continue
        lines.append(
            f"| {_label(r)} | {r.n_episodes} | {_fmt_ci(s['score'])} | {s['seat_acc_rms'][0]:.3f} "
            f"| {s['seat_acc_wk_rms'][0]:.3f} | {s['tire_defl_front_rms'][0]:.3f} | {s['tire_defl_rear_rms'][0]:.3f} "
            f"| {s['travel_front_rms'][0]:.3f} | {m['seat_acc_rms']:.4f} | {m['travel_limit_hits']:.1f} "
            f"| {m['tire_liftoffs']:.1f} | {m['actuator_power_mean']:.1f} |"
        )
    return lines


def _csv(rows_by_split: Mapping[str, Sequence[PolicyRow]]) -> str:
    public = rows_by_split["public"]
    fields = ["policy", "privileged", "n_episodes", "score", "score_ci_low", "score_ci_high"]
    for m in RATIO_METRICS:
        fields += [m, f"{m}_score", f"{m}_score_ci_low", f"{m}_score_ci_high"]
    fields += list(ABSOLUTE)
    if "held_out" in rows_by_split:
        fields += ["held_out_n_episodes", "held_out_score", "held_out_score_ci_low", "held_out_score_ci_high",
                   "held_out_seat_acc_rms"]  # fmt: skip
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    w.writeheader()
    held = {r.policy: r for r in rows_by_split.get("held_out", [])}
    for r in public:
        row: dict[str, Any] = {"policy": r.policy, "privileged": r.privileged, "n_episodes": r.n_episodes}
        if r.n_episodes:
            row.update(score=r.scores["score"][0], score_ci_low=r.scores["score"][1],
                       score_ci_high=r.scores["score"][2])  # fmt: skip
            for m in RATIO_METRICS:
                row[m] = r.means[m]
                row[f"{m}_score"], row[f"{m}_score_ci_low"], row[f"{m}_score_ci_high"] = r.scores[m]
            for m in ABSOLUTE:
                row[m] = r.means[m]
        h = held.get(r.policy)
        if h is not None:
            row["held_out_n_episodes"] = h.n_episodes
            if h.n_episodes:
                row["held_out_score"], row["held_out_score_ci_low"], row["held_out_score_ci_high"] = h.scores["score"]
                row["held_out_seat_acc_rms"] = h.means["seat_acc_rms"]
        w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    return buf.getvalue()


def _markdown(meta: Mapping[str, Any], rows_by_split: Mapping[str, Sequence[PolicyRow]],
              per_scenario: Mapping[str, Mapping[str, float]]) -> str:  # fmt: skip
    lines = [f"# Leaderboard: suite `{meta['suite']}` v{meta['suite_version']}", "",
             f"halfcar_env {meta['package_version']}; {meta['n_scenarios']} scenarios; reference: "
             f"passive (default design). Scores are ratios to passive on the same road and seed "
             f"(lower is better): IQM over episodes [95 % bootstrap CI]. `score` = mean of the f1, f2, "
             f"f3 ratios (seat acceleration, front and rear tire deflection). Privileged policies read "
             f"the full state and the road.", ""]  # fmt: skip
    for split, rows in rows_by_split.items():
        title = "Public seeds" if split == "public" else "Held-out seeds (reported separately)"
        lines += [f"## {title}", "", "Seat acc to travel f: IQM ratio to passive. Seat acc RMS, limit hits "
                  "(samples), lift-offs (samples) and power: means per episode.", ""] + _md_table(rows) + [""]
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
    lines += ["Plots: `scores.png` (scores with CIs), `psd.png` (seat-acceleration PSD against passive), "
              "`traces.png` (time traces on the trace scenario).", ""]  # fmt: skip
    return "\n".join(lines)


def _per_scenario(results: Sequence[EpisodeResult], reference: Sequence[EpisodeResult],
                  policies: Sequence[str], scenarios: Sequence[str]) -> dict[str, dict[str, float]]:  # fmt: skip
    ref = {r.key: r.metrics for r in reference if r.split == "public"}
    out: dict[str, dict[str, float]] = {}
    for pol in policies:
        out[pol] = {}
        for sc in scenarios:
            v = [np.mean([r.metrics[m] / ref[r.key][m] for m in _PAPER])
                 for r in results if r.policy == pol and r.scenario == sc and r.split == "public" and r.metrics]
            out[pol][sc] = float(iqm(np.array(v))) if v else float("nan")
    return out


def _png(fig: Any) -> bytes:
    buf = io.BytesIO()
    # No "Software" stamp: the PNG bytes depend only on the data.
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    return buf.getvalue()


def _plots(rows: Sequence[PolicyRow], traces: Mapping[str, Mapping[str, Any]], trace_name: str) -> dict[str, bytes]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out: dict[str, bytes] = {}
    shown = [r for r in rows if r.n_episodes]
    metrics = ["score", "seat_acc_rms", "seat_acc_wk_rms", "tire_defl_front_rms", "tire_defl_rear_rms", "travel_front_rms"]
    fig, axes = plt.subplots(1, len(metrics), figsize=(3.0 * len(metrics), 0.45 * len(shown) + 1.6), sharey=True)
    y = np.arange(len(shown))
    for ax, m in zip(axes, metrics):
        pts = np.array([r.scores[m] for r in shown])
        ax.errorbar(pts[:, 0], y, xerr=[pts[:, 0] - pts[:, 1], pts[:, 2] - pts[:, 0]], fmt="o", capsize=3)
        ax.axvline(1.0, color="k", lw=0.8, ls="--")
        ax.set_title(m.replace("_rms", ""), fontsize=9)
        ax.set_xlabel("ratio to passive")
    axes[0].set_yticks(y, [_label(r) for r in shown], fontsize=8)
    axes[0].invert_yaxis()
    fig.suptitle("IQM over episodes, 95 % bootstrap CI (lower is better)", fontsize=10)
    fig.tight_layout()
    out["scores.png"] = _png(fig)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for pol, tr in traces.items():
        fs = 1.0 / float(tr["dt"])
        f, p = scipy.signal.welch(np.asarray(tr["seat_acc"]), fs=fs, nperseg=min(256, len(tr["seat_acc"])))
        style = dict(color="k", lw=2.0, ls="--") if pol == "passive" else dict(lw=1.0)
        ax.loglog(f[1:], p[1:], label=pol, **style)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("seat acceleration PSD [(m/s²)²/Hz]")
    ax.set_title(f"Seat acceleration PSD on {trace_name} (passive dashed)")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    out["psd.png"] = _png(fig)
    plt.close(fig)

    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for pol, tr in traces.items():
        style = dict(color="k", lw=1.4, ls="--") if pol == "passive" else dict(lw=0.8)
        t = np.asarray(tr["t"])
        axes[0].plot(t, tr["seat_acc"], label=pol, **style)
        axes[1].plot(t, np.asarray(tr["travel_front"]) * 1e3, **style)
        axes[2].plot(t, np.asarray(tr["force_front"]) / 1e3, **style)
    axes[0].set_ylabel("seat acc [m/s²]")
    axes[1].set_ylabel("front travel [mm]")
    axes[2].set_ylabel("front force [kN]")
    axes[2].set_xlabel("time [s]")
    axes[0].legend(fontsize=7, ncol=4)
    axes[0].set_title(f"Time traces on {trace_name}")
    fig.tight_layout()
    out["traces.png"] = _png(fig)
    plt.close(fig)
    return out


def render(meta: Mapping[str, Any], results: Sequence[EpisodeResult], reference: Sequence[EpisodeResult],
           controllers: Mapping[str, Any], scenarios: Sequence[str], splits: Sequence[str],
           trace_name: str, plots: bool = True) -> dict[str, bytes]:  # fmt: skip
    """All leaderboard files as {file name: bytes}."""
    rows_by_split = {sp: aggregate(results, reference, controllers, sp) for sp in splits}
    per_scen = _per_scenario(results, reference, list(controllers), scenarios)
    traces = {r.policy: r.trace for r in results if r.trace is not None}
    doc = {
        **meta,
        "splits": {sp: [{"policy": r.policy, "privileged": r.privileged, "description": r.description,
                         "n_episodes": r.n_episodes, "skipped_scenarios": list(r.skipped),
                         "scores": {k: {"iqm": v[0], "ci_low": v[1], "ci_high": v[2]} for k, v in r.scores.items()},
                         "means": dict(r.means)} for r in rows]
                   for sp, rows in rows_by_split.items()},  # fmt: skip
        "units": {**RATIO_METRICS, **ABSOLUTE},
        "episodes": [{"policy": r.policy, "scenario": r.scenario, "seed": r.seed, "split": r.split,
                      "n_steps": r.n_steps, "metrics": dict(r.metrics)} for r in results],  # fmt: skip
    }
    files = {
        "leaderboard.md": _markdown(meta, rows_by_split, per_scen).encode(),
        "leaderboard.csv": _csv(rows_by_split).encode(),
        "leaderboard.json": (json.dumps(doc, indent=1, allow_nan=True) + "\n").encode(),
    }
    if plots and traces:
        files.update(_plots(rows_by_split["public"], traces, trace_name))
    return files
