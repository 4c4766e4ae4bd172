"""Files of ``python -m baselines.pareto``: pareto.csv, pareto.json, pareto.md and the figures.

Everything is rendered in memory (:func:`render` returns name -> bytes) and written by
the caller as one file set. Figures (matplotlib, Agg):

``pareto_f1_f2.png``, ``pareto_f1_f3.png``  the two planes of the paper's Figs. 4-5: the
                                         passive front (front.csv), the active points
                                         coloured by actuator power, each policy;
``pareto_3d.png``                        the three objectives together;
``pareto_hv.png``                        hypervolumes (study units) of the fronts.

Where active control moves the front most (``pareto.md``, ``pareto.json["regions"]``):
every point q of the passive front gets the largest uniform improvement any point a
of the active front achieves over it, ``delta(q) = max_a min_i (q_i - a_i) / s_i``
(s: the HV units, DEFAULT_DESIGN's objectives; > 0 means a dominates q by at least
delta s_i in every objective, the additive epsilon indicator's margin). The front is
split by the objective each point is best at relative to the front's own range
(comfort = f1, front grip = f2, rear grip = f3), and the region with the largest
median delta is the one active control moves most.
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from halfcar_env.util.io import csv_text

from .pareto import OUTPUT_FILES, ParetoResult, Point, hypervolume, non_dominated

__all__ = ["CSV_HEADER", "FIGURE_NAMES", "REGIONS", "regions", "render", "sweep_front"]

CSV_HEADER = ("policy", "kind", "actuator", "design", "f1 [m/s^2]", "f2 [m]", "f3 [m]", "power [W]",
              "power_net [W]", "dominated_by_passive_front", "on_active_front", "w_seat", "w_tire_front",
              "w_tire_rear")  # fmt: skip
FIGURE_NAMES = tuple(n for n in OUTPUT_FILES if n.endswith(".png"))
REGIONS = ("comfort (low f1)", "front grip (low f2)", "rear grip (low f3)")
_LABELS = ("f1: RMS seat acceleration [m/s$^2$]", "f2: RMS front tire deflection [mm]",
           "f3: RMS rear tire deflection [mm]")  # fmt: skip
_UNIT = (1.0, 1e3, 1e3)  # plotted units: m/s^2, mm, mm


def _active_F(result: ParetoResult) -> NDArray[np.float64]:
    return np.array([result.points[i].f for i in result.active_front], dtype=np.float64).reshape(-1, 3)


def sweep_front(result: ParetoResult) -> tuple[int, ...]:
    """Indices (into result.points) of the non-dominated LQR sweep points (no road preview)."""
    idx = [i for i, p in enumerate(result.points) if p.kind == "sweep"]
    F = np.array([result.points[i].f for i in idx]).reshape(-1, 3)
    return tuple(idx[j] for j in non_dominated(F))


def regions(result: ParetoResult, front: tuple[int, ...] | None = None) -> list[dict[str, Any]]:
    """Per region of the passive front: its size, the median and largest delta, the active point behind it.

    ``front``: indices of the active points to measure (default: the active front).
    """
    st = result.study
    front = result.active_front if front is None else front
    Fp = st.front_F / st.scale
    Fa = np.array([result.points[i].f for i in front], dtype=np.float64).reshape(-1, 3) / st.scale
    if len(Fa) == 0:
        return []
    margin = np.min(Fp[:, None, :] - Fa[None, :, :], axis=2)  # (n_passive, n_active): min_i (q_i - a_i)
    best = np.argmax(margin, axis=1)
    delta = margin[np.arange(len(Fp)), best]
    lo, hi = Fp.min(axis=0), Fp.max(axis=0)
    rel = (Fp - lo) / np.where(hi > lo, hi - lo, 1.0)
    region = np.argmin(rel, axis=1)
    out = []
    for r, name in enumerate(REGIONS):
        sel = np.flatnonzero(region == r)
        if sel.size == 0:
            continue
        # the active point that gives the largest delta most often in this region
        who = np.bincount(best[sel], minlength=len(Fa))
        k = int(np.argmax(who))
        p = result.points[front[k]]
        out.append({"region": name, "n_passive": int(sel.size), "median_delta": float(np.median(delta[sel])),
                    "max_delta": float(delta[sel].max()), "dominated_share": float(np.mean(delta[sel] > 0.0)),
                    "by": p.policy, "by_power": p.power})  # fmt: skip
    return out


def _subset_hv(result: ParetoResult) -> list[tuple[str, float]]:
    st = result.study
    groups: dict[str, list[Point]] = {}
    for p in result.points:
        if p.kind == "passive":
            continue
        key = f"LQR sweep ({p.design})" if p.kind == "sweep" else f"policies ({p.actuator.replace('_', '-')})"
        groups.setdefault(key, []).append(p)
    bars = [("passive front\n(NSGA-II)", result.hv_passive)]
    for key in sorted(groups):
        F = np.array([p.f for p in groups[key]])
        bars.append((key.replace(" (", "\n("), hypervolume(F[non_dominated(F)], st)))
    bars += [("active front\n(all)", result.hv_active), ("passive and\nactive", result.hv_union)]
    return bars


def _csv(result: ParetoResult) -> str:
    on_front = set(result.active_front)
    rows = []
    for i, p in enumerate(result.points):
        w = p.weighting or (None, None, None)
        rows.append((p.policy, p.kind, p.actuator, p.design, *p.f, p.power, p.power_net,
                     int(p.dominated_by_passive_front), int(i in on_front), *w))  # fmt: skip
    return csv_text(CSV_HEADER, rows, where="pareto.csv")


def _json(result: ParetoResult, regs: list[dict[str, Any]], sweep_regs: list[dict[str, Any]]) -> dict[str, Any]:
    st = result.study
    return {
        "study": str(st.path),
        "settings": st.settings.to_dict(),
        "hv_passive": result.hv_passive,
        "hv_active": result.hv_active,
        "hv_union": result.hv_union,
        "hv_gain": result.hv_active / result.hv_passive - 1.0,
        "hv_study_archive": st.hv_archive,
        "hv_scale": st.scale.tolist(),
        "hv_reference": st.reference,
        "passive_check_max_rel_diff": result.passive_check,
        "front_size": int(len(st.front_F)),
        "active_front": [result.points[i].policy for i in result.active_front],
        "regions": regs,
        "regions_lqr_sweep": sweep_regs,
        "points": [{"policy": p.policy, "kind": p.kind, "actuator": p.actuator, "design": p.design, "f": list(p.f),
                    "power": p.power, "power_net": p.power_net,
                    "dominated_by_passive_front": p.dominated_by_passive_front,
                    "weighting": None if p.weighting is None else list(p.weighting)} for p in result.points],
        "seconds": result.seconds,
    }  # fmt: skip


def _pct(v: float) -> str:
    return f"{100.0 * v:+.1f} %"


def _region_lines(regs: list[dict[str, Any]], what: str) -> list[str]:
    top = max(regs, key=lambda r: r["median_delta"])
    lines = [
        f"{what} moves the **{top['region']}** end of the passive front most: its best point beats those designs "
        f"by a median {top['median_delta']:.1%} of the centre design's value in *every* objective at once "
        f"(largest {top['max_delta']:.1%}), mostly `{top['by']}` at {top['by_power']:.0f} W mean positive "
        f"actuator power.",
        "",
        "| region of the passive front | designs | median uniform gain | largest | dominated by active | mostly by | "
        "power [W] |",
        "|---|---|---|---|---|---|---|",
    ]
    lines += [f"| {r['region']} | {r['n_passive']} | {r['median_delta']:.1%} | {r['max_delta']:.1%} | "
              f"{r['dominated_share']:.0%} | `{r['by']}` | {r['by_power']:.0f} |" for r in regs]  # fmt: skip
    return [*lines, ""]


def _markdown(result: ParetoResult, regs: list[dict[str, Any]], sweep_regs: list[dict[str, Any]]) -> str:
    st = result.study
    s = st.settings
    gain = result.hv_active / result.hv_passive - 1.0
    lines = [
        f"# Active against passive on the paper's axes: {st.path}",
        "",
        f"Road: ISO 8608 classes {'->'.join(s.road_classes)}, {s.segment_length:g} m each, road seed {s.road_seed}; "
        f"{s.speed:g} m/s, Newmark dt = {s.dt:g} s; NSGA-II {s.pop_size} x {s.generations}, seed {s.seed}. "
        "Every policy drives that road in control mode, one Newmark step per env step (float64 road tables); "
        "f1-f3 are eqs. (22)-(24) over the study's samples, t = 0 included, so they compare directly with "
        "front.csv.",
        "",
        "| hypervolume (study units, reference 4, 4, 4) | value |",
        "|---|---|",
        f"| passive front (front.csv, {len(st.front_F)} designs) | {result.hv_passive:.6f} |",
        f"| active front ({len(result.active_front)} non-dominated controlled points) | {result.hv_active:.6f} |",
        f"| **gain of active over passive** | **{_pct(gain)}** |",
        f"| passive front and active points together | {result.hv_union:.6f} |",
        f"| study's own archive HV (result.json) | {st.hv_archive:.6f} |",
        "",
        f"Passive centre design through the control path against `evaluate_designs`: max relative difference "
        f"{result.passive_check:.1e}.",
        "",
    ]
    if regs:
        lines += ["## Where active control moves the front", "",
                  "Uniform gain of a passive design q: the largest margin by which one active point a beats it in "
                  "every objective, max_a min_i (q_i - a_i) / f_i(centre). Regions: the objective each passive "
                  "design is best at, relative to the front's range.", ""]  # fmt: skip
        lines += _region_lines(regs, "The active front")
        if sweep_regs:
            lines += _region_lines(sweep_regs, "The LQR sweep alone (full state, no road preview)")
        semi = [p for p in result.points if p.actuator == "semi_active"]
        if semi:
            n_dom = sum(p.dominated_by_passive_front for p in semi)
            lines += [f"Semi-active: {n_dom} of {len(semi)} semi-active points are dominated by the passive front "
                      f"(they sit on the centre design, which the NSGA-II front dominates).", ""]  # fmt: skip
        best = _active_F(result).min(axis=0)
        lo = st.front_F.min(axis=0)
        lines += ["Best single objective, active front against the passive front's extreme: "
                  + ", ".join(f"f{i + 1} {best[i] * _UNIT[i]:.4g} vs {lo[i] * _UNIT[i]:.4g} {u} ({_pct(best[i] / lo[i] - 1)})"
                              for i, u in enumerate(("m/s^2", "mm", "mm"))) + ".", ""]  # fmt: skip
    lines += ["## Points", "",
              "| policy | actuator | design | f1 [m/s^2] | f2 [mm] | f3 [mm] | f / f(centre) | power [W] | "
              "dominated by the passive front |",
              "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    front = _front_names(result)
    for p in result.points:
        if p.kind == "sweep" and p.policy not in front:
            continue  # the table shows the sweep's front members (pareto.csv has every point)
        n = np.asarray(p.f) / st.scale
        lines.append(f"| `{p.policy}` | {p.actuator} | {p.design} | {p.f[0]:.4f} | {p.f[1] * 1e3:.4f} | "
                     f"{p.f[2] * 1e3:.4f} | {n[0]:.3f}, {n[1]:.3f}, {n[2]:.3f} | {p.power:.1f} | "
                     f"{'yes' if p.dominated_by_passive_front else 'no'} |")  # fmt: skip
    lines += ["", "Sweep points off the active front are in pareto.csv. Power: the mean over the Newmark samples of "
              "the mechanical power the actuators put in, regeneration not credited.", "", "## Figures", ""]
    lines += [f"![{n}]({n})" for n in FIGURE_NAMES]
    return "\n".join(lines) + "\n"


def _front_names(result: ParetoResult) -> set[str]:
    return {result.points[i].policy for i in result.active_front}


# ---------------------------------------------------------------------- figures


def _png(fig: Any) -> bytes:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=130, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


_MARKERS = "osD^vP*Xhp<>"


def _short(name: str) -> str:
    """A legend label: ``ppo:results/.../ppo-seed0`` -> ``ppo:ppo-seed0``."""
    algo, sep, path = name.partition(":")
    return f"{algo}:{Path(path).name}" if sep and "/" in path else name


def _policy_points(result: ParetoResult) -> list[Point]:
    return [p for p in result.points if p.kind != "sweep"]


def _plane(result: ParetoResult, j: int) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    st = result.study
    fig, ax = plt.subplots(figsize=(8.2, 5.6))
    u0, uj = _UNIT[0], _UNIT[j]
    ax.scatter(st.front_F[:, 0] * u0, st.front_F[:, j] * uj, s=14, c="0.6", label="passive front (NSGA-II)", zorder=2)
    sweep = [p for p in result.points if p.kind == "sweep"]
    sc = None
    if sweep:
        F = np.array([p.f for p in sweep])
        P = np.array([p.power for p in sweep])
        on = np.array([p.policy in _front_names(result) for p in sweep])
        sc = ax.scatter(F[:, 0] * u0, F[:, j] * uj, c=P, cmap="viridis", s=np.where(on, 34, 14),
                        edgecolors=["k" if o else "none" for o in on], linewidths=0.6, label="LQR sweep (ringed: active front)",
                        zorder=3)  # fmt: skip
        fig.colorbar(sc, ax=ax, label="LQR sweep: mean actuator power [W]")
    tab20 = plt.get_cmap("tab20")
    for k, p in enumerate(_policy_points(result)):
        c = tab20(((2 * k) % 20 if k < 10 else (2 * k + 1) % 20) / 19.0)
        x, y, marker, label = p.f[0] * u0, p.f[j] * uj, _MARKERS[k % len(_MARKERS)], f"{_short(p.policy)} ({p.power:.0f} W)"
        if p.actuator == "semi_active":  # hollow markers
            ax.scatter(x, y, marker=marker, s=70, facecolors="none", edgecolors=[c], linewidths=1.6, label=label,
                       zorder=4)  # fmt: skip
        else:
            ax.scatter(x, y, marker=marker, s=70, c=[c], edgecolors="k", linewidths=0.7, label=label, zorder=4)
    ax.set_xlabel(_LABELS[0])
    ax.set_ylabel(_LABELS[j])
    ax.set_title(f"f1-f{j + 1} plane: active control beside the passive Pareto front")
    ax.grid(True, alpha=0.3)
    leg = ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3, framealpha=0.9)
    handles: list[Any] = list(leg.legend_handles)
    for h, t in zip(handles, leg.get_texts()):
        if t.get_text().startswith("LQR sweep") and hasattr(h, "set_array"):
            h.set_array(None)  # not the colour of one power value
            h.set_facecolor("tab:cyan")
    return _png(fig)


def _three_d(result: ParetoResult) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    st = result.study
    fig = plt.figure(figsize=(8.0, 6.4))
    ax = fig.add_subplot(projection="3d")
    F = st.front_F * np.array(_UNIT)
    ax.scatter(F[:, 0], F[:, 1], F[:, 2], s=10, c="0.55", label="passive front (NSGA-II)", depthshade=False)
    A = _active_F(result) * np.array(_UNIT)
    if len(A):
        P = np.array([result.points[i].power for i in result.active_front])
        sc = ax.scatter(A[:, 0], A[:, 1], A[:, 2], c=P, cmap="viridis", s=26, edgecolors="k", linewidths=0.4,
                        label="active front", depthshade=False)  # fmt: skip
        fig.colorbar(sc, ax=ax, shrink=0.6, pad=0.12, label="mean actuator power [W]")
    ref = [p for p in result.points if p.kind == "passive"]
    for k, p in enumerate(ref):
        ax.scatter(*(np.asarray(p.f) * _UNIT), marker=_MARKERS[k % len(_MARKERS)], s=60, c="tab:red", label=p.policy,
                   depthshade=False)  # fmt: skip
    ax.set_xlabel("f1 [m/s$^2$]")
    ax.set_ylabel("f2 [mm]")
    ax.set_zlabel("f3 [mm]")
    ax.set_title("Passive and active fronts, three objectives")
    ax.view_init(elev=22, azim=-60)
    ax.legend(fontsize=8, loc="upper left")
    return _png(fig)


def _hv_bars(result: ParetoResult) -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bars = _subset_hv(result)
    fig, ax = plt.subplots(figsize=(8.0, 4.4))
    colours = ["0.6"] + ["tab:blue"] * (len(bars) - 3) + ["tab:green", "tab:olive"]
    x = np.arange(len(bars))
    ax.bar(x, [v for _, v in bars], color=colours)
    for xi, (_, v) in zip(x, bars):
        ax.text(float(xi), v, f"{v:.2f}\n({_pct(v / result.hv_passive - 1.0)})" if xi else f"{v:.2f}", ha="center",
                va="bottom", fontsize=8)  # fmt: skip
    ax.set_xticks(x, [n for n, _ in bars], fontsize=8)
    ax.set_ylabel("hypervolume (study units, ref. 4, 4, 4)")
    ax.set_ylim(0, max(v for _, v in bars) * 1.18)
    ax.set_title("Hypervolume: passive NSGA-II front against active control")
    ax.grid(True, axis="y", alpha=0.3)
    return _png(fig)


def render(result: ParetoResult) -> dict[str, bytes]:
    """Every output file of ``result`` as bytes, by name (:data:`baselines.pareto.OUTPUT_FILES`)."""
    regs = regions(result)
    sweep_regs = regions(result, sweep_front(result)) if any(p.kind == "sweep" for p in result.points) else []
    files = {
        "pareto.csv": _csv(result).encode(),
        "pareto.json": (json.dumps(_json(result, regs, sweep_regs), indent=2) + "\n").encode(),
        "pareto.md": _markdown(result, regs, sweep_regs).encode(),
        "pareto_f1_f2.png": _plane(result, 1),
        "pareto_f1_f3.png": _plane(result, 2),
        "pareto_3d.png": _three_d(result),
        "pareto_hv.png": _hv_bars(result),
    }
    assert set(files) == set(OUTPUT_FILES)
    return files
