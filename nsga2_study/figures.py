"""The paper's figures for a finished study, as PNG files (matplotlib, Agg backend).

* ``fig3_road.png``            Fig. 3: road heights under the front and rear wheels.
* ``fig4_front_f1_f2.png``     Fig. 4: the front in the f1-f2 plane, extremes A and B.
* ``fig5_front_f1_f3.png``     Fig. 5: the front in the f1-f3 plane, extremes C and D.
* ``fig6_front_3d.png``        Fig. 6: the 3-D front with every extreme and the knee K.
* ``fig7_response.png``        Fig. 7: z, dz/dt, d2z/dt2 of all five DOF for design A.
* ``fig8_objective_signals.png`` Fig. 8: the signals behind f1, f2, f3 for design A.
* ``hypervolume.png``          the hypervolume per generation (archive and population).

Backend Agg is selected on a private figure canvas, so importing this module never
changes the caller's pyplot backend and works without a display.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

import halfcar_env as hc

from .study import HV_REFERENCE

__all__ = ["FIGURE_NAMES", "render_figures"]

FIGURE_NAMES = (
    "fig3_road.png", "fig4_front_f1_f2.png", "fig5_front_f1_f3.png", "fig6_front_3d.png",
    "fig7_response.png", "fig8_objective_signals.png", "hypervolume.png",
)  # fmt: skip

_MARK = {"A": "o", "B": "s", "C": "D", "D": "^", "K": "*"}
_DOF = ("z_c [m]", "z_s [m]", "theta [rad]", "z_tf [m]", "z_tr [m]")


def _figure(width: float, height: float) -> Any:
    # A Figure with its own Agg canvas: no pyplot state, no GUI backend, thread-safe.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _png(fig: Any) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


#: Offsets [points] of the labels of the study's extremes and of the paper's designs, chosen
#: so that neighbouring points' labels do not overlap (each label has a leader line).
_OFFSETS = {"A": (-34, 16), "B": (18, -20), "C": (-34, 16), "D": (18, 12), "K": (16, 22)}
_PAPER_OFFSETS = {"A": (22, -18), "B": (24, 8), "C": (22, -18), "D": (24, 8)}
_MM = 1e3  # tire deflections are plotted in mm


def _groups(points: Sequence[tuple[str, NDArray[np.float64]]], tol: float = 1e-9) -> list[tuple[str, NDArray[np.float64]]]:
    """Points that coincide (relative tol) merged into one, labelled "A = C"."""
    out: list[tuple[list[str], NDArray[np.float64]]] = []
    for name, f in points:
        for names, g in out:
            if np.allclose(f, g, rtol=tol, atol=0.0):
                names.append(name)
                break
        else:
            out.append(([name], np.asarray(f)))
    return [(" = ".join(names), g) for names, g in out]


def _plane(fig: Any, F: NDArray[np.float64], extremes: Sequence[dict[str, Any]], j: int,
           paper_F: NDArray[np.float64] | None) -> None:  # fmt: skip
    """The front in the f1-f_j plane with every extreme and the paper's four designs, labelled."""
    ax = fig.add_subplot()
    ax.scatter(F[:, 0], _MM * F[:, j], s=10, c="tab:blue", alpha=0.6, label="final front (this study)", zorder=1)
    if paper_F is not None:
        ax.scatter(paper_F[:, 0], _MM * paper_F[:, j], s=60, marker="x", c="0.25", label="paper's designs A-D, this road",
                   zorder=2)  # fmt: skip
        for name, f in _groups([(k, paper_F[i]) for i, k in enumerate("ABCD")]):
            ax.annotate(f"paper {name}", (f[0], _MM * f[j]), xytext=_PAPER_OFFSETS[name[0]], textcoords="offset points",
                        fontsize=8, color="0.25", arrowprops={"arrowstyle": "-", "color": "0.5", "lw": 0.6})  # fmt: skip
    for name, f in _groups([(e["point"], np.asarray(e["f"])) for e in extremes]):
        ax.scatter(f[0], _MM * f[j], s=90, marker=_MARK[name[0]], c="tab:red", edgecolors="k", zorder=3,
                   label="this study's extremes A-D and knee K")  # fmt: skip
        ax.annotate(name, (f[0], _MM * f[j]), xytext=_OFFSETS[name[0]], textcoords="offset points", fontsize=10,
                    fontweight="bold", arrowprops={"arrowstyle": "-", "color": "k", "lw": 0.6})  # fmt: skip
    ax.set_xlabel("f1: RMS seat acceleration [m/s$^2$]")
    ax.set_ylabel(f"f{j + 1}: RMS {'front' if j == 1 else 'rear'} tire deflection [mm]")
    ax.grid(alpha=0.3)
    # outside the axes: the legend never hides a point
    fig.legend(*_dedupe(ax.get_legend_handles_labels()), loc="outside right upper", fontsize=8)


def _dedupe(handles_labels: tuple[list[Any], list[str]]) -> tuple[list[Any], list[str]]:
    seen: dict[str, Any] = {}
    for h, lab in zip(*handles_labels):
        seen.setdefault(lab, h)
    return list(seen.values()), list(seen)


def _fig_road(road_inputs: hc.RoadInputs, title: str) -> bytes:
    fig = _figure(9, 4)
    t = road_inputs.t
    ax = fig.add_subplot()
    ax.plot(t, 1e3 * road_inputs.z_front, lw=0.7, label="front wheel $z_{Rf}(t)$")
    ax.plot(t, 1e3 * road_inputs.z_rear, lw=0.7, label=f"rear wheel $z_{{Rr}}(t)$ (lag {road_inputs.tau:.3f} s)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("road height [mm]")
    ax.set_title(f"Fig. 3 - road profile ({title})")
    ax.grid(alpha=0.3)
    ax.legend()
    return _png(fig)


def _fig_plane(F: NDArray[np.float64], extremes: Sequence[dict[str, Any]], j: int,
               paper_F: NDArray[np.float64] | None) -> bytes:  # fmt: skip
    fig = _figure(8.5, 5.2)
    _plane(fig, F, extremes, j, paper_F)
    fig.axes[0].set_title(f"Fig. {3 + j} - front in the f1-f{j + 1} plane")
    return _png(fig)


def _fig_3d(F: NDArray[np.float64], extremes: Sequence[dict[str, Any]]) -> bytes:
    fig = _figure(8, 6.5)
    ax = fig.add_subplot(projection="3d")
    # colour = f1, the paper's comfort objective, so the comfort-road-holding trade-off reads along the front
    sc = ax.scatter(F[:, 0], _MM * F[:, 1], _MM * F[:, 2], s=8, c=F[:, 0], cmap="viridis", alpha=0.7)
    for name, f in _groups([(e["point"], np.asarray(e["f"])) for e in extremes]):
        # named in the legend by marker, not by text on the plot: close points never pile up
        ax.scatter(f[0], _MM * f[1], _MM * f[2], s=80, marker=_MARK[name[0]], c="tab:red", edgecolors="k",
                   label=f"{name}: ({f[0]:.3g} m/s$^2$, {_MM * f[1]:.3g} mm, {_MM * f[2]:.3g} mm)")  # fmt: skip
    ax.legend(loc="upper left", fontsize=8, title="extremes (f1, f2, f3)", title_fontsize=8)
    ax.set_xlabel("f1 [m/s$^2$]", labelpad=8)
    ax.set_ylabel("f2: front tire [mm]", labelpad=8)
    ax.set_zlabel("f3: rear tire [mm]", labelpad=10)
    ax.tick_params(axis="z", pad=4)
    fig.colorbar(sc, ax=ax, shrink=0.6, pad=0.1, label="colour: f1, RMS seat acceleration [m/s$^2$]")
    ax.set_title("Fig. 6 - front in the f1-f2-f3 space (red: the extremes A-D and the knee K)")
    return _png(fig)


def _fig_response(sim: hc.SimulationResult) -> bytes:
    fig = _figure(12, 10)
    axes = fig.subplots(5, 3, sharex=True)
    for i, name in enumerate(_DOF):
        for k, (data, suffix) in enumerate(((sim.z, ""), (sim.zd, "/s"), (sim.zdd, "/s$^2$"))):
            axes[i, k].plot(sim.t, data[i], lw=0.5)
            unit = name.split("[")[1].rstrip("]")
            dname = name.split(" ")[0]
            prefix = ("", "d", "d$^2$")[k]
            axes[i, k].set_ylabel(f"{prefix}{dname} [{unit}{suffix}]", fontsize=8)
            axes[i, k].grid(alpha=0.3)
    for k in range(3):
        axes[-1, k].set_xlabel("time [s]")
    fig.suptitle("Fig. 7 - displacements, velocities and accelerations, design A (min f1)")
    return _png(fig)


def _fig_signals(sim: hc.SimulationResult) -> bytes:
    fig = _figure(10, 7)
    axes = fig.subplots(3, 1, sharex=True)
    signals = (
        (sim.seat_acceleration, "seat acceleration [m/s$^2$]", "f1"),
        (sim.tire_deflection_front, "front tire deflection [m]", "f2"),
        (sim.tire_deflection_rear, "rear tire deflection [m]", "f3"),
    )
    for ax, (s, label, fname) in zip(axes, signals):
        rms = float(np.sqrt(np.mean(s * s)))
        ax.plot(sim.t, s, lw=0.5)
        ax.axhline(rms, color="tab:red", lw=1, ls="--", label=f"RMS = {fname} = {rms:.4g}")
        ax.axhline(-rms, color="tab:red", lw=1, ls="--")
        ax.set_ylabel(label, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("Fig. 8 - signals of the objectives, design A (min f1)")
    return _png(fig)


def _fig_hypervolume(hv_rows: Sequence[Sequence[Any]]) -> bytes:
    rows = np.asarray([r[:4] for r in hv_rows], dtype=np.float64)
    fig = _figure(7, 6)
    ax, gap = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1))
    ax.plot(rows[:, 0], rows[:, 2], lw=1.2, label="hv: archive of every first-front design (never decreases)")
    ax.plot(rows[:, 0], rows[:, 3], lw=0.8, alpha=0.8, label="hv_population: current first front")
    ax.set_ylabel(f"hypervolume (f / f(DEFAULT_DESIGN), ref = {HV_REFERENCE:g})")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    ax.set_title("Hypervolume per generation")
    gap.plot(rows[:, 0], rows[:, 2] - rows[:, 3], lw=0.8, c="tab:red")
    gap.set_ylabel("hv - hv_population")
    gap.set_xlabel("generation")
    gap.set_xscale("log" if rows[-1, 0] > 50 else "linear")
    gap.grid(alpha=0.3)
    return _png(fig)


def render_figures(
    *,
    road_inputs: hc.RoadInputs,
    sim: hc.SimulationResult,
    front_F: NDArray[np.float64],
    extremes: Sequence[dict[str, Any]],
    hv_rows: Sequence[Sequence[Any]],
    title: str,
    paper_F: NDArray[np.float64] | None = None,
) -> dict[str, bytes]:
    """Every figure of :data:`FIGURE_NAMES` as PNG bytes (written by the caller, as one set).

    ``sim`` is the time response of the min-f1 design (point A) on the study's road,
    ``road_inputs`` the wheel inputs of that run, ``extremes`` the rows of
    ``extremes.csv`` as dicts with keys ``point``, ``x``, ``f``, ``paper_F`` the
    paper's designs A-D evaluated on the same road (marked in Figs. 4-5).
    """
    pngs = (_fig_road(road_inputs, title), _fig_plane(front_F, extremes, 1, paper_F),
            _fig_plane(front_F, extremes, 2, paper_F), _fig_3d(front_F, extremes), _fig_response(sim),
            _fig_signals(sim), _fig_hypervolume(hv_rows))  # fmt: skip
    return dict(zip(FIGURE_NAMES, pngs, strict=True))
