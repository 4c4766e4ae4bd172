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

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

import halfcar_env as hc
from halfcar_env.util.io import atomic_write

from .study import HV_REFERENCE

__all__ = ["FIGURE_NAMES", "write_figures"]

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


def _save(fig: Any, path: Path) -> None:
    with atomic_write(path, "wb", fsync=False) as f:
        fig.savefig(f, format="png")


def _plane(
    fig: Any, F: NDArray[np.float64], extremes: Sequence[dict[str, Any]], j: int, labels: str,
    paper_F: NDArray[np.float64] | None,
) -> None:  # fmt: skip
    ax = fig.add_subplot()
    ax.scatter(F[:, 0], F[:, j], s=10, c="tab:blue", alpha=0.6, label="final front")
    if paper_F is not None:
        ax.scatter(paper_F[:, 0], paper_F[:, j], s=60, marker="x", c="0.3", label="paper's A-D on this road")
        for k, f in zip("ABCD", paper_F):
            if k in labels:
                ax.annotate(f" paper {k}", (f[0], f[j]), fontsize=8, color="0.3")
    for e in extremes:
        if e["point"] in labels:
            f = e["f"]
            ax.scatter(f[0], f[j], s=90, marker=_MARK[e["point"]], c="tab:red", edgecolors="k", zorder=3)
            ax.annotate(f" {e['point']}", (f[0], f[j]), fontsize=11, fontweight="bold")
    ax.set_xlabel("f1: RMS seat acceleration [m/s$^2$]")
    ax.set_ylabel(f"f{j + 1}: RMS {'front' if j == 1 else 'rear'} tire deflection [m]")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right")


def write_figures(
    out: Path,
    *,
    road_inputs: hc.RoadInputs,
    sim: hc.SimulationResult,
    front_F: NDArray[np.float64],
    extremes: Sequence[dict[str, Any]],
    hv_rows: Sequence[Sequence[Any]],
    title: str,
    paper_F: NDArray[np.float64] | None = None,
) -> list[Path]:
    """Write every figure of :data:`FIGURE_NAMES` into ``out``; returns their paths.

    ``sim`` is the time response of the min-f1 design (point A) on the study's road,
    ``road_inputs`` the wheel inputs of that run, ``extremes`` the rows of
    ``extremes.csv`` as dicts with keys ``point``, ``x``, ``f``, ``paper_F`` the
    paper's designs A-D evaluated on the same road (marked in Figs. 4-5).
    """
    out = Path(out)
    paths = [out / n for n in FIGURE_NAMES]
    t = road_inputs.t

    fig = _figure(9, 4)
    ax = fig.add_subplot()
    ax.plot(t, 1e3 * road_inputs.z_front, lw=0.7, label="front wheel $z_{Rf}(t)$")
    ax.plot(t, 1e3 * road_inputs.z_rear, lw=0.7, label=f"rear wheel $z_{{Rr}}(t)$ (lag {road_inputs.tau:.3f} s)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("road height [mm]")
    ax.set_title(f"Fig. 3 - road profile ({title})")
    ax.grid(alpha=0.3)
    ax.legend()
    _save(fig, paths[0])

    fig = _figure(6.5, 5)
    _plane(fig, front_F, extremes, 1, "AB", paper_F)
    fig.axes[0].set_title("Fig. 4 - front in the f1-f2 plane")
    _save(fig, paths[1])

    fig = _figure(6.5, 5)
    _plane(fig, front_F, extremes, 2, "CD", paper_F)
    fig.axes[0].set_title("Fig. 5 - front in the f1-f3 plane")
    _save(fig, paths[2])

    fig = _figure(7, 6)
    ax = fig.add_subplot(projection="3d")
    ax.scatter(front_F[:, 0], front_F[:, 1], front_F[:, 2], s=8, c=front_F[:, 0], cmap="viridis", alpha=0.7)
    for e in extremes:
        f = e["f"]
        ax.scatter(f[0], f[1], f[2], s=80, marker=_MARK[e["point"]], c="tab:red", edgecolors="k")
        ax.text(f[0], f[1], f[2], f"  {e['point']}", fontsize=10, fontweight="bold")
    ax.set_xlabel("f1 [m/s$^2$]")
    ax.set_ylabel("f2 [m]")
    ax.set_zlabel("f3 [m]")
    ax.set_title("Fig. 6 - front in the f1-f2-f3 space")
    _save(fig, paths[3])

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
    _save(fig, paths[4])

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
    _save(fig, paths[5])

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
    _save(fig, paths[6])
    return paths
