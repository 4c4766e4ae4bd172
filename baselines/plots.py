"""Leaderboard figures: scores, performance profiles, seat-acceleration PSD, time traces (PNG bytes).

Each figure is a private :class:`matplotlib.figure.Figure` (no pyplot state, Agg
canvas), saved without a software stamp so the bytes depend only on the data.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import scipy.signal

from .report import EpisodeResult, PolicyRow
from .stats import profile_ci

__all__ = ["METRIC_TITLES", "render_plots"]

#: Panel titles of scores.png: the metric in words (all are ratios to passive, [-]).
METRIC_TITLES: dict[str, str] = {
    "score": "Score: mean of f1, f2, f3",
    "seat_acc_rms": "Seat acceleration RMS (f1)",
    "seat_acc_wk_rms": "Seat acceleration, ISO 2631 Wk",
    "tire_defl_front_rms": "Front tire deflection RMS (f2)",
    "tire_defl_rear_rms": "Rear tire deflection RMS (f3)",
    "travel_front_rms": "Front suspension travel RMS",
    "travel_rear_rms": "Rear suspension travel RMS",
}
PSD_SEGMENT = 256  # [samples] Welch segment: 2.56 s at 10 ms, 0.39 Hz resolution
TRACE_WINDOW = 2.0  # [s] of the trace episode shown in traces.png
_STYLES = ("-", "--", "-.", ":")


def _figure(w: float, h: float) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h))
    FigureCanvasAgg(fig)
    return fig


def _png(fig: Any) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    return buf.getvalue()


#: 16 distinguishable line colours: tab10, then six that stay apart from it (navy, gold,
#: bronze, black-green, magenta, slate) rather than darker shades of its red or olive.
_COLOURS = (*(f"C{i}" for i in range(10)), "#000080", "#e6ab02", "#a6761d", "#1b4d3e", "#e7298a", "#708090")


def _style(i: int, policy: str) -> dict[str, Any]:
    """Distinguishable lines: passive black, others 16 colours and cycling line styles
    (two policies that drive alike still show as two lines)."""
    if policy == "passive":
        return {"color": "k", "lw": 1.8, "ls": "-"}
    return {"color": _COLOURS[i % len(_COLOURS)], "lw": 1.2, "ls": _STYLES[i % 3]}  # neighbours differ in style too


def short_name(policy: str) -> str:
    """A policy spec without its directories (``sac:results/.../sac-seed*`` -> ``sac:sac-seed*``)."""
    algo, sep, path = policy.partition(":")
    return f"{algo}:{Path(path).name}" if sep and path else policy


def _label(row: PolicyRow) -> str:
    """Short name, training seeds, * privileged, † ran only some scenarios."""
    seeds = f" ({len(row.train_seeds)} seeds)" if len(row.train_seeds) > 1 else ""
    return f"{short_name(row.policy)}{seeds}{' *' if row.privileged else ''}{' †' if row.skipped else ''}"


def _scores(rows: Sequence[PolicyRow]) -> bytes:
    shown = sorted([r for r in rows if r.n_episodes], key=lambda r: r.scores["score"][0])
    n_cols = 4
    fig = _figure(12.0, 2.0 + 0.36 * len(shown) * 2)
    axes = fig.subplots(2, n_cols, sharey=True)
    y = np.arange(len(shown))
    for ax, m in zip(axes.flat, METRIC_TITLES):
        pts = np.array([r.scores[m] for r in shown])
        ax.errorbar(pts[:, 0], y, xerr=[pts[:, 0] - pts[:, 1], pts[:, 2] - pts[:, 0]], fmt="o", ms=4, capsize=3,
                    color="C0" if m != "score" else "C3")  # fmt: skip
        ax.axvline(1.0, color="k", lw=0.8, ls="--")
        ax.set_title(METRIC_TITLES[m], fontsize=8.5)
        ax.set_xlabel("ratio to passive [-]", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, axis="x", alpha=0.3)
    ax = axes.flat[len(METRIC_TITLES)]
    ax.barh(y, [r.means["chatter"] for r in shown], color="C2")
    ax.set_title("Force chatter (step change / RMS)", fontsize=8.5)
    ax.set_xlabel("chatter [-] (mean per episode)", fontsize=8)
    ax.tick_params(labelsize=7)
    for row in axes:
        row[0].set_yticks(y, [_label(r) for r in shown], fontsize=7)
    axes[0, 0].invert_yaxis()
    fig.suptitle("Public seeds: IQM over episodes with 95 % stratified-bootstrap CI (lower is better; * privileged; "
                 "† only the scenarios of its training env, e.g. active)", fontsize=10)  # fmt: skip
    # a fixed layout (tight_layout costs a second here); the left margin fits the longest label
    longest = max(len(_label(r)) for r in shown)
    fig.subplots_adjust(left=min(0.35, 0.02 + 0.0062 * longest), right=0.985, top=1.0 - 0.6 / fig.get_figheight(),
                        bottom=0.55 / fig.get_figheight(), hspace=0.9 / max(len(shown), 4) + 0.2, wspace=0.12)  # fmt: skip
    return _png(fig)


def _profiles(rows: Sequence[PolicyRow], profiles: Mapping[str, tuple[Mapping[str, np.ndarray], Sequence[str]]],
              actuators: Mapping[str, str]) -> bytes:
    """One panel per actuator mode: a policy's profile over the episodes of that mode's scenarios."""
    modes = sorted(set(actuators.values()) or {"active"})
    shown = [r for r in rows if r.n_episodes]
    allv = np.concatenate([profiles[r.policy][0]["score"].ravel() for r in shown])
    taus = np.linspace(max(0.0, allv.min() - 0.02), allv.max() + 0.02, 300)
    fig = _figure(6.0 * len(modes), 5.0)
    axes = np.atleast_1d(fig.subplots(1, len(modes), sharey=True))
    for ax, mode in zip(axes, modes):
        for i, r in enumerate(shown):
            values, strata = profiles[r.policy]
            cols = np.array([actuators.get(s, "active") == mode for s in strata], dtype=bool)
            if not cols.any():
                continue
            point, lo, hi = profile_ci(values["score"][:, cols], np.asarray(strata)[cols], taus)
            st = _style(i, r.policy)
            ax.plot(taus, point, label=_label(r), **st)
            ax.fill_between(taus, lo, hi, color=st["color"], alpha=0.12, lw=0)
        ax.axvline(1.0, color="k", lw=0.6, ls=":")
        ax.set_xlabel("score τ (mean of f1, f2, f3 ratios to passive) [-]")
        ax.set_title(f"{mode.replace('_', '-')} scenarios", fontsize=9)
        ax.legend(fontsize=7, loc="lower right", ncol=2)
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("fraction of episodes with score < τ")
    fig.suptitle("Performance profiles, public seeds, with 95 % stratified-bootstrap bands (further left is better)",
                 fontsize=10)  # fmt: skip
    fig.tight_layout()
    return _png(fig)


def _psd(traces: Sequence[EpisodeResult], order: Sequence[str], trace_name: str) -> bytes:
    fig = _figure(8.0, 5.0)
    ax = fig.subplots()
    for i, pol in enumerate(order):
        mine = [r.trace for r in traces if r.policy == pol and r.trace is not None]
        if not mine:
            continue
        psds = []
        for tr in mine:
            x = np.asarray(tr["seat_acc"])
            f, p = scipy.signal.welch(x, fs=1.0 / float(tr["dt"]), nperseg=min(PSD_SEGMENT, x.size))
            psds.append(p)
        ax.loglog(f[1:], np.mean(psds, axis=0)[1:], label=short_name(pol), **_style(i, pol))
    n = len({r.seed for r in traces})
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("seat acceleration PSD [(m/s²)²/Hz]")
    ax.set_title(f"Seat acceleration PSD on {trace_name}: Welch, averaged over {n} public seeds", fontsize=10)
    ax.legend(fontsize=7, ncol=2)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return _png(fig)


def _traces(traces: Sequence[EpisodeResult], rows: Sequence[PolicyRow], trace_name: str) -> bytes:
    """Two columns (sensor-based; privileged), each with passive, so every panel has few lines."""
    seed = min(r.seed for r in traces)
    order = [r.policy for r in rows]
    groups = [[r.policy for r in rows if not r.privileged], [r.policy for r in rows if r.privileged or r.policy == "passive"]]
    fig = _figure(12.0, 8.0)
    axes = fig.subplots(3, 2, sharex=True, sharey="row")
    for col, members in enumerate(groups):
        for pol in members:
            tr = next((r.trace for r in traces if r.policy == pol and r.seed == seed and r.trace is not None), None)
            if tr is None:
                continue
            t = np.asarray(tr["t"])
            sel = (t >= t[-1] / 2) & (t < t[-1] / 2 + TRACE_WINDOW)
            st = _style(order.index(pol), pol)
            axes[0, col].plot(t[sel], np.asarray(tr["seat_acc"])[sel], label=short_name(pol), **st)
            axes[1, col].plot(t[sel], np.asarray(tr["travel_front"])[sel] * 1e3, **st)
            axes[2, col].plot(t[sel], np.asarray(tr["force_front"])[sel] / 1e3, **st)
        axes[0, col].legend(fontsize=7, ncol=3, loc="lower left", bbox_to_anchor=(0.0, 1.02))
        axes[2, col].set_xlabel("time [s]")
    axes[0, 0].set_ylabel("seat acceleration [m/s²]")
    axes[1, 0].set_ylabel("front suspension travel [mm]")
    axes[2, 0].set_ylabel("front actuator / damper force [kN]")
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"Time traces on {trace_name}, seed {seed}, {TRACE_WINDOW:g} s from mid-road: sensor-based "
                 f"policies (left), privileged (right)", fontsize=10)  # fmt: skip
    fig.subplots_adjust(left=0.07, right=0.99, top=0.86, bottom=0.07, hspace=0.12, wspace=0.05)
    return _png(fig)


def render_plots(rows: Sequence[PolicyRow], traces: Sequence[EpisodeResult],
                 profiles: Mapping[str, tuple[Mapping[str, np.ndarray], Sequence[str]]],
                 trace_name: str, actuators: Mapping[str, str]) -> dict[str, bytes]:  # fmt: skip
    """scores.png, profiles.png, psd.png, traces.png (``actuators``: scenario -> actuator mode)."""
    order = [r.policy for r in rows]
    return {"scores.png": _scores(rows), "profiles.png": _profiles(rows, profiles, actuators),
            "psd.png": _psd(traces, order, trace_name), "traces.png": _traces(traces, rows, trace_name)}  # fmt: skip
