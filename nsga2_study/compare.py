"""The study beside the paper's Table 3, and why the numbers differ (NOTES item 7).

Everything here is *measured*, never tuned: the paper's designs A-D are evaluated on
the study's own road and model, the spectral oracle gives the expected RMS values on
stationary ISO 8608 roads as a sanity check, and a few one-at-a-time variations
(time step, road realisation, segment length, units, the road's lowest spatial
frequency) show which unknowns of the paper could and could not explain the gap.
The study's model and road are not changed by any of this.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

import halfcar_env as hc

from .problem import StudySettings

__all__ = ["paper_comparison_markdown", "seat_mode"]

_NAMES = ("k_s", "c_s", "k_f", "c_f", "k_r", "c_r")
_PAPER_ROLE = {"A": "min f1 (f1-f2 plane)", "B": "min f2", "C": "min f1 (f1-f3 plane)", "D": "min f3"}


def seat_mode(design: NDArray[np.float64], speed: float, params: hc.VehicleParams | None = None) -> tuple[float, float, float]:
    """(frequency [Hz], damping ratio, excited spatial frequency [cycle/m]) of the seat on a fixed body."""
    p = params or hc.VehicleParams()
    k_s, c_s = float(design[0]), float(design[1])
    f = np.sqrt(k_s / p.m_c) / (2 * np.pi)
    zeta = c_s / (2 * np.sqrt(k_s * p.m_c))
    return float(f), float(zeta), float(f / speed)


def _row(label: str, x: Any, f: Any) -> str:
    xs = " | ".join(f"{v:,.2f}" for v in x)
    return f"| {label} | {xs} | {f[0]:.5f} | {f[1]:.5f} | {f[2]:.5f} |"


def _combined_spectral(X: NDArray[np.float64], s: StudySettings, band: tuple[float, float] = hc.DEFAULT_BAND) -> NDArray[np.float64]:
    """Expected RMS over the composite road: segments weighted by their length (equal here)."""
    ms = np.mean([hc.spectral_objectives(X, c, s.speed, band=band) ** 2 for c in s.road_classes], axis=0)
    return np.sqrt(ms)


def paper_comparison_markdown(
    s: StudySettings, extremes: list[dict[str, Any]], paper_F_ours: NDArray[np.float64]
) -> str:
    """Markdown sections comparing a finished study with Table 3."""
    ours = {e["point"]: e for e in extremes}
    paper_X = np.array([hc.PAPER_DESIGNS[k] for k in "ABCD"])
    paper_F = np.array([hc.PAPER_OBJECTIVES[k] for k in "ABCD"])
    head = "| | " + " | ".join(f"{n} [{u}]" for n, u in zip(_NAMES, hc.DESIGN_UNITS)) + " | f1 [m/s^2] | f2 [m] | f3 [m] |"
    sep = "|---" * 10 + "|"
    out = [
        "## Table 3 beside this study",
        "",
        "For each extreme point: the paper's design and objectives (Table 3), the paper's design "
        "re-evaluated on this study's road and model, and this study's own extreme design.",
        "",
        head,
        sep,
    ]
    for i, k in enumerate("ABCD"):
        out.append(_row(f"**{k}** paper ({_PAPER_ROLE[k]})", paper_X[i], paper_F[i]))
        out.append(_row(f"{k} paper design, this road", paper_X[i], paper_F_ours[i]))
        out.append(_row(f"{k} this study", ours[k]["x"], ours[k]["f"]))
    out.append(_row("K this study (knee)", ours["K"]["x"], ours["K"]["f"]))

    fA_paper_design = paper_F_ours[0]
    our_A = ours["A"]["f"]
    better = our_A[0] <= fA_paper_design[0]
    out += [
        "",
        f"On this road the study's min-f1 design reaches f1 = {our_A[0]:.4f} m/s^2, "
        f"{'at most' if better else 'MORE than'} the {fA_paper_design[0]:.4f} m/s^2 of the paper's design A "
        f"({100 * (our_A[0] / fA_paper_design[0] - 1):+.1f} %): "
        + ("the optimiser finds a design at least as good as the paper's for the paper's own goal."
           if better else "the optimiser did not reach the paper's design on this road (too few generations?)."),
        "",
        "Each extreme in its own objective, on this road (lower is better):",
        "",
        "| point | objective | this study | paper's design | change |",
        "|---|---|---|---|---|",
    ]
    for k, j in (("A", 0), ("B", 1), ("D", 2)):
        a, b = ours[k]["f"][j], paper_F_ours["ABCD".index(k)][j]
        out.append(f"| {k} | f{j + 1} | {a:.5g} | {b:.5g} | {100 * (a / b - 1):+.1f} % |")
    if np.array_equal(ours["K"]["x"], ours["A"]["x"]):
        gaps = [100 * (ours["A"]["f"][j] / ours[p]["f"][j] - 1) for p, j in (("B", 1), ("D", 2))]
        out += ["", f"The knee K coincides with A here: the min-f1 design is within {gaps[0]:.1f} % of the "
                f"best f2 and {gaps[1]:.1f} % of the best f3, while the f2 and f3 extremes pay with a much "
                "larger f1, so on the front normalised to its own range A is the best compromise."]
    out += [
        "",
        "Ratios paper / this road for the paper's designs (1 would be a perfect match):",
        "",
        "| design | f1 | f2 | f3 |",
        "|---|---|---|---|",
    ]
    for i, k in enumerate("ABCD"):
        r = paper_F[i] / paper_F_ours[i]
        out.append(f"| {k} | {r[0]:.3f} | {r[1]:.3f} | {r[2]:.3f} |")

    A = paper_X[:1]
    out += _spectral_section(s, A, fA_paper_design, paper_F[0])
    out += _unknowns_section(s, A, fA_paper_design, paper_F[0], np.asarray(ours["A"]["x"]))
    return "\n".join(out)


def _spectral_section(s: StudySettings, A: NDArray[np.float64], f_ours: NDArray[np.float64],
                      f_paper: NDArray[np.float64]) -> list[str]:  # fmt: skip
    """Sanity check of design A's time-domain objectives with the spectral oracle."""
    per_class = {c: hc.spectral_objectives(A, c, s.speed)[0] for c in dict.fromkeys(s.road_classes)}
    comb = _combined_spectral(A, s)[0]
    out = [
        "",
        "## Sanity check: expected RMS from the frequency response",
        "",
        "`halfcar_env.spectral_objectives` gives the expected RMS on a long stationary road of one "
        "class (ISO 8608 geometric-mean level, band 0.011-2.83 cycle/m). Over the composite road the "
        "mean squares add in proportion to the segment lengths. Paper design A:",
        "",
        "| road | f1 [m/s^2] | f2 [m] | f3 [m] |",
        "|---|---|---|---|",
    ]
    for c, f in per_class.items():
        out.append(f"| class {c}, expected | {f[0]:.4f} | {f[1]:.5f} | {f[2]:.5f} |")
    out.append(f"| {'->'.join(s.road_classes)} composite, expected | {comb[0]:.4f} | {comb[1]:.5f} | {comb[2]:.5f} |")
    out.append(f"| this study's road (one realisation) | {f_ours[0]:.4f} | {f_ours[1]:.5f} | {f_ours[2]:.5f} |")
    out.append(f"| paper, Table 3 | {f_paper[0]:.4f} | {f_paper[1]:.5f} | {f_paper[2]:.5f} |")
    out += ["", "The time-domain value agrees with the expectation to within the scatter of one finite "
            "realisation; the paper's f1 lies far below even a pure class-A road.", ""]
    return out


def _unknowns_section(
    s: StudySettings,
    A: NDArray[np.float64],
    f_ours: NDArray[np.float64],
    f_paper: NDArray[np.float64],
    our_x: NDArray[np.float64],
) -> list[str]:
    """One-at-a-time variations of what the paper leaves open, for paper design A."""
    rows: list[tuple[str, NDArray[np.float64]]] = []
    base_road = hc.Road.iso8608(s.road_classes, s.segment_length, seed=s.road_seed)
    dt_rel = []
    for dt in (2 * s.dt, 5 * s.dt):
        try:
            f = hc.evaluate_designs(A, base_road, s.speed, dt)[0]
        except ValueError:  # too coarse for this road/model: skip
            continue
        rows.append((f"dt = {dt:g} s (instead of {s.dt:g})", f))
        dt_rel.append(abs(f[0] / f_ours[0] - 1))
    seeds = [s.road_seed + k for k in range(1, 5)]
    Fs = np.array([hc.evaluate_designs(A, hc.Road.iso8608(s.road_classes, s.segment_length, seed=k), s.speed, s.dt)[0]
                   for k in seeds])  # fmt: skip
    rows.append((f"other road seeds {seeds[0]}-{seeds[-1]}: min", Fs.min(axis=0)))
    rows.append((f"other road seeds {seeds[0]}-{seeds[-1]}: max", Fs.max(axis=0)))
    long_road = hc.Road.iso8608(s.road_classes, 5 * s.segment_length, seed=s.road_seed)
    f_long = hc.evaluate_designs(A, long_road, s.speed, s.dt)[0]
    rows.append((f"segments of {5 * s.segment_length:g} m", f_long))
    f_g = f_ours[0] / 9.80665
    rows.append(("f1 expressed in g (9.80665 m/s^2)", np.array([f_g, f_ours[1], f_ours[2]])))
    band_rows = {}
    for n_lo in (0.05, 0.1, 0.2, 0.5):
        band_rows[n_lo] = _combined_spectral(A, s, (n_lo, hc.DEFAULT_BAND[1]))[0]
        rows.append((f"expected, road band starting at {n_lo:g} cycle/m", band_rows[n_lo]))
    spread = max(abs(Fs[:, 0].min() / f_ours[0] - 1), abs(Fs[:, 0].max() / f_ours[0] - 1), abs(f_long[0] / f_ours[0] - 1))
    f_seat, zeta, n_seat = seat_mode(A[0], s.speed)
    our_f_seat, our_zeta, _ = seat_mode(our_x, s.speed)
    out = [
        "## Why the magnitudes differ",
        "",
        "The paper does not state the segment lengths, the road realisation or band, the time step "
        "or how f1 was scaled (NOTES items 5, 7). Varying each of these one at a time, for the "
        "paper's design A (the model and the study's road are not changed):",
        "",
        "| variation | f1 [m/s^2] | f2 [m] | f3 [m] | f1 / paper |",
        "|---|---|---|---|---|",
        f"| this study's road | {f_ours[0]:.4f} | {f_ours[1]:.5f} | {f_ours[2]:.5f} | {f_ours[0] / f_paper[0]:.1f} |",
    ]
    for label, f in rows:
        out.append(f"| {label} | {f[0]:.4f} | {f[1]:.5f} | {f[2]:.5f} | {f[0] / f_paper[0]:.1f} |")
    out.append(f"| paper, Table 3 | {f_paper[0]:.4f} | {f_paper[1]:.5f} | {f_paper[2]:.5f} | 1.0 |")
    out += [
        "",
        f"* **f2 and f3 agree within a factor of about {max(f_ours[1] / f_paper[1], f_ours[2] / f_paper[2]):.1f}; "
        f"f1 is {f_ours[0] / f_paper[0]:.0f} times the paper's.** A road that is simply rougher or smoother "
        "would scale all three by the same factor (they are linear in the road amplitude), so no choice "
        "of class level, units of G_d or segment length explains both at once.",
        f"* **Not the time step**: coarser steps change f1 by at most {100 * max(dt_rel, default=0):.2g} %. "
        f"**Not the realisation or the segment lengths**: other seeds and 5x longer segments move f1 "
        f"by at most {100 * spread:.0f} %. **Not units alone**: f1 in g would still be "
        f"{f_g / f_paper[0]:.1f} times the paper's value.",
        f"* **The road's long wavelengths would.** Paper design A has a seat spring of {A[0, 0]:,.0f} N/m "
        f"and the seat damper at its lower bound ({A[0, 1]:.0f} N s/m): a seat resonance at "
        f"{f_seat:.2f} Hz with damping ratio {zeta:.3f}, excited at {s.speed:g} m/s by wavelengths of "
        f"{1 / n_seat:.1f} m ({n_seat:.3f} cycle/m). The full ISO band drives it hard, which is why "
        f"f1 is large here; without wavelengths longer than 5 m (band from 0.2 cycle/m) the expected "
        f"f1 falls to {band_rows[0.2][0]:.3f} m/s^2, the paper's order of magnitude, while f2 and f3 "
        f"change by less than a factor {max(f_ours[1] / band_rows[0.2][1], f_ours[2] / band_rows[0.2][2]):.1f}. A lightly "
        "damped seat is only an f1-optimum if the road barely excites it - consistent with a paper "
        "road poor in long wavelengths (a coarse harmonic set, a short synthetic profile or a "
        "high-pass), though the paper does not say. This study keeps the full ISO 8608 band "
        "(NOTES item 8) and does not tune the road to match (NOTES item 7).",
        f"* **Hence the designs differ too.** This study's min-f1 design has k_s = {our_x[0]:,.0f} N/m "
        f"(bounds {hc.DESIGN_LOWER[0]:,.0f}-{hc.DESIGN_UPPER[0]:,.0f}) and c_s = {our_x[1]:,.0f} N s/m: "
        f"a seat mode at {our_f_seat:.2f} Hz with damping ratio {our_zeta:.2f}. On the full-band road "
        "the optimiser puts the seat resonance "
        + ("as low as the bounds allow and damps it, " if our_x[0] < 1.05 * hc.DESIGN_LOWER[0] else "elsewhere, ")
        + f"instead of the paper's {f_seat:.2f} Hz seat with damping ratio {zeta:.3f}.",
    ]
    return out
