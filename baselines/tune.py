"""Tune the classical controllers' gains per actuator mode: ``python -m baselines.tune``.

    python -m baselines.tune                       # every controller, the standard suite
    python -m baselines.tune --controllers skyhook --workers 2

For each controller (:data:`SPACES`) and each actuator mode (semi-active: each law)
the candidates are the untuned gains (:data:`UNTUNED`), the law switched off (the
passive car; velocity feedback only) and a scrambled Sobol design
of the mode's search space (``scipy.stats.qmc.Sobol``, fixed seed; log-uniform for
gains, uniform for fractions), each rounded to 3 significant digits. Every
candidate drives the suite's **public** episodes of that actuator mode and gets the
leaderboard's score (IQM over episodes of the mean of the f1, f2, f3 ratios to the
passive car on the same road). The best admissible candidate -- one that hits the
travel limit no more often than the passive car or the untuned gains (whichever hits
more) and, for the active LQR, whose mean chatter (:func:`baselines.evaluate.force_metrics`) stays within the space's
``chatter_limit`` -- is then scored on the **held-out** episodes, as are the
untuned gains. Everything (gains, space, every candidate's score) is written
to ``baselines/tuned/<controller>.yaml``, which the controllers read.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import scipy.stats
import yaml

from halfcar_env.util.cli import OneLineArgumentParser, int_option
from halfcar_env.util.io import atomic_write_text

from .controllers import TUNED_DIR, Controller, Groundhook, Hybrid, Passive, Skyhook, _tuned_file
from .evaluate import run_episode
from .lqr import LQR, LQRWeights
from .report import paper_ratio
from .suites import Episode, Suite, SuiteError, load_suite

__all__ = ["SPACES", "UNTUNED", "Param", "Space", "admissible_result", "candidates", "main", "tune_mode"]

SOBOL_SEED = 20240607  # fixed: the same candidates every run


@dataclass(frozen=True)
class Param:
    """One searched gain: its range and how candidates spread over it."""

    low: float
    high: float
    scale: str = "log"  # "log" (log-uniform) or "linear"

    def at(self, u: float) -> float:
        """The gain at the unit-cube coordinate ``u`` in [0, 1)."""
        if self.scale == "log":
            return self.low * (self.high / self.low) ** u
        return self.low + (self.high - self.low) * u


@dataclass(frozen=True)
class Space:
    """A mode's search: searched gains, fixed ones, 2^m Sobol points, an optional chatter cap."""

    params: Mapping[str, Param]
    fixed: Mapping[str, float] = field(default_factory=dict)
    n: int = 16  # Sobol points (a power of 2)
    chatter_limit: float | None = None  # [-] on the mean chatter over the tuning episodes


_C_SKY = Param(1_000.0, 100_000.0)  # [N s/m]
_C_GND = Param(10.0, 30_000.0)  # [N s/m]
_BASE = Param(0.0, 1.0, "linear")  # [-] fraction of the passive damping kept (semi-active)

#: The search of each controller and mode (``semi_active_onoff``: the on-off law).
SPACES: dict[str, dict[str, Space]] = {
    # LQRWeights fields; the active force must not chatter (0.35: content below ~5.6 Hz, see README)
    "lqr": {"active": Space({"force": Param(0.003, 0.3), "force_rate": Param(0.1, 10.0),
                             "suspension_travel": Param(0.01, 1.0)}, n=32, chatter_limit=0.35),
            "semi_active": Space({"force": Param(0.003, 0.3), "force_rate": Param(0.01, 10.0),
                                  "suspension_travel": Param(0.01, 1.0)}, n=16)},
    "skyhook": {"active": Space({"c_sky": _C_SKY}),
                "semi_active": Space({"c_sky": _C_SKY, "base_damping": _BASE}),
                "semi_active_onoff": Space({"c_sky": _C_SKY, "base_damping": _BASE})},
    "groundhook": {"active": Space({"c_gnd": _C_GND}),
                   "semi_active": Space({"c_gnd": _C_GND, "base_damping": _BASE}),
                   "semi_active_onoff": Space({"c_gnd": _C_GND, "base_damping": _BASE})},
    # alpha fixed: the two gains set the blend
    "hybrid": {"active": Space({"c_sky": _C_SKY, "c_gnd": _C_GND}, {"alpha": 0.5}),
               "semi_active": Space({"c_sky": _C_SKY, "c_gnd": _C_GND, "base_damping": _BASE}, {"alpha": 0.5}, 32),
               "semi_active_onoff": Space({"c_sky": _C_SKY, "c_gnd": _C_GND, "base_damping": _BASE},
                                          {"alpha": 0.5}, 32)},
}  # fmt: skip

#: The constants the controllers used before tuning (the first candidate of every search).
UNTUNED: dict[str, dict[str, float]] = {
    "skyhook": {"c_sky": 20_000.0, "base_damping": 0.0},
    "groundhook": {"c_gnd": 1_000.0, "base_damping": 0.0},
    "hybrid": {"alpha": 0.7, "c_sky": 20_000.0, "c_gnd": 4_000.0, "base_damping": 0.0},
    "lqr": {k: getattr(LQRWeights(), k) for k in ("force", "force_rate", "suspension_travel")},
}


def _mode(mode: str) -> tuple[str, str]:
    """(actuator, semi-active law) of a tuning mode."""
    return ("semi_active", "onoff") if mode == "semi_active_onoff" else (mode, "continuous")


def build(controller: str, mode: str, gains: Mapping[str, float]) -> Controller:
    """The controller with these gains for this mode (nothing read from the tuned files)."""
    actuator, law = _mode(mode)
    g = dict(gains)
    if actuator == "active":
        g.pop("base_damping", None)
    elif controller != "lqr":
        g.setdefault("base_damping", 0.0)
    if controller == "lqr":
        return LQR(LQRWeights(**g))
    cls = {"skyhook": Skyhook, "groundhook": Groundhook, "hybrid": Hybrid}[controller]
    return cls(law=law, **g)


def _round(x: float) -> float:
    return float(f"{x:.3g}")


def candidates(controller: str, mode: str) -> list[dict[str, float]]:
    """The untuned gains, the law switched off (the passive car), then the Sobol points of the space.

    Sobol points are rounded to 3 significant digits. The "off" candidate (velocity
    feedback only: every law gain 0, the semi-active damper keeping the passive
    damping) makes sure a law that cannot beat the passive car is tuned to it.
    """
    space = SPACES[controller][mode]
    names = list(space.params)
    u = scipy.stats.qmc.Sobol(len(names), scramble=True, seed=SOBOL_SEED).random(space.n)
    out = [{k: v for k, v in UNTUNED[controller].items() if k in {*names, *space.fixed}}]
    if controller != "lqr":
        off = {k: (1.0 if k == "base_damping" else 0.0) for k in names}
        out.append({**off, **space.fixed})
    for row in u:
        g = {k: _round(float(space.params[k].at(row[i]))) for i, k in enumerate(names)}
        out.append({**g, **space.fixed})
    return out


@dataclass(frozen=True)
class _Task:
    controller: str
    mode: str
    gains: Mapping[str, float]
    episodes: tuple[Episode, ...]
    reference: tuple[Mapping[str, float], ...]  # passive metrics, one per episode


def _score(task: _Task) -> dict[str, float]:
    """The leaderboard score (IQM of the f1-f3 ratio), mean chatter and limit hits of one candidate."""
    ctrl = build(task.controller, task.mode, task.gains)
    ratios, chatter, hits = [], [], []
    for ep, ref in zip(task.episodes, task.reference):
        m = run_episode(ctrl, ep).metrics
        ratios.append(paper_ratio(m, ref))
        chatter.append(m["chatter"])
        hits.append(m["travel_limit_hits"])
    return {"score": float(scipy.stats.trim_mean(ratios, 0.25)), "chatter": float(np.mean(chatter)),
            "limit_hits": float(np.mean(hits))}  # fmt: skip


def _episodes(suite: Suite, mode: str, split: str) -> tuple[tuple[Episode, ...], tuple[Mapping[str, float], ...]]:
    actuator, _ = _mode(mode)
    eps = tuple(e for e in suite.episodes(split) if e.scenario.actuator == actuator)
    return eps, tuple(run_episode(Passive(), e).metrics for e in eps)


def admissible_result(result: Mapping[str, float], chatter_limit: float | None, hits_cap: float) -> bool:
    """A candidate may win if its force does not chatter (where capped) and it hits the travel
    limit no more often than ``hits_cap`` -- the passive car or the untuned gains, whichever hits
    more, on the same episodes (means per episode): tuning must not trade bump-stop hits for score."""
    return (chatter_limit is None or result["chatter"] <= chatter_limit) and result["limit_hits"] <= hits_cap


def tune_mode(suite: Suite, controller: str, mode: str, client: Any = None) -> dict[str, Any]:
    """Search one controller's gains for one mode; the record written to the YAML file."""
    from halfcar_env.util.distributed import map_tasks

    space = SPACES[controller][mode]
    public, public_ref = _episodes(suite, mode, "public")
    cands = candidates(controller, mode)
    results = map_tasks(_score, [_Task(controller, mode, g, public, public_ref) for g in cands], client=client)
    limit = space.chatter_limit
    passive_hits = float(np.mean([m["travel_limit_hits"] for m in public_ref]))
    hits_cap = max(passive_hits, results[0]["limit_hits"])  # the passive car's or the untuned gains'
    admissible = [i for i, r in enumerate(results) if admissible_result(r, limit, hits_cap)]
    if not admissible:  # nothing meets the caps: the least chattering candidate
        admissible = [int(np.argmin([r["chatter"] for r in results]))]
    best = min(admissible, key=lambda i: results[i]["score"])
    record: dict[str, Any] = {"gains": dict(cands[best])}
    if "held_out" in suite.seeds:
        held, held_ref = _episodes(suite, mode, "held_out")
        tuned_h, untuned_h = map_tasks(_score, [_Task(controller, mode, cands[best], held, held_ref),
                                                _Task(controller, mode, cands[0], held, held_ref)], client=client)
        record["held_out"] = {"tuned": tuned_h, "untuned": untuned_h}
    record["public"] = {"tuned": results[best], "untuned": results[0]}
    record["search"] = {
        "space": {k: {"low": p.low, "high": p.high, "scale": p.scale} for k, p in space.params.items()},
        "fixed": dict(space.fixed), "sobol_points": space.n, "chatter_limit": limit,
        "passive_limit_hits": passive_hits, "limit_hits_cap": hits_cap,
        "candidates": [{**g, **{k: round(v, 5) for k, v in r.items()}} for g, r in zip(cands, results)],
    }  # fmt: skip
    return record


def _document(controller: str, suite: Suite, modes: Mapping[str, Any]) -> str:
    head = {
        "controller": controller,
        "tuned_on": {"suite": suite.name, "suite_version": suite.version, "suite_sha256": suite.sha256,
                     "split": "public", "scored_on": "held_out"},
        "objective": "leaderboard score: IQM over episodes of mean(f1, f2, f3 ratio to passive on the same road)",
        "design": f"untuned gains, law off (= passive; velocity feedback only), scrambled Sobol points "
                  f"(scipy.stats.qmc.Sobol, seed {SOBOL_SEED}, 3 significant digits)",
    }  # fmt: skip
    text = yaml.safe_dump({**head, "modes": dict(modes)}, sort_keys=False, width=120)
    return ("# Tuned gains of the " + controller + " controller, per actuator mode, and the search behind them.\n"
            "# Written by `python -m baselines.tune`: rerun it rather than editing by hand.\n" + text)


def tune(controllers: Sequence[str], suite: Suite, out: Path = TUNED_DIR, client: Any = None,
         log: Any = None) -> dict[str, Path]:  # fmt: skip
    """Tune ``controllers`` on ``suite`` and write one YAML file each into ``out``."""
    written = {}
    out.mkdir(parents=True, exist_ok=True)
    for name in controllers:
        modes = {}
        for mode in SPACES[name]:
            t0 = time.perf_counter()
            modes[mode] = tune_mode(suite, name, mode, client)
            if log is not None:
                pub = modes[mode]["public"]["tuned"]
                print(f"{name} {mode}: {modes[mode]['gains']} score {pub['score']:.4f} chatter {pub['chatter']:.3f} "
                      f"({time.perf_counter() - t0:.0f} s)", file=log)  # fmt: skip
        path = out / f"{name}.yaml"
        atomic_write_text(path, _document(name, suite, modes))
        written[name] = path
    _tuned_file.cache_clear()
    return written


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point; returns the exit status."""
    ap = OneLineArgumentParser(prog="python -m baselines.tune",
                               description="Tune the classical controllers' gains per actuator mode "
                                           "(public seeds; held-out seeds scored) into baselines/tuned/*.yaml.")
    ap.add_argument("--controllers", default=",".join(SPACES), help=f"comma-separated, from {', '.join(SPACES)}")
    ap.add_argument("--suite", default="standard", help="the tuning suite (its public and held-out seeds)")
    ap.add_argument("--out", default=str(TUNED_DIR), help="directory of the tuned-gains files")
    ap.add_argument("--workers", type=int_option("--workers", 1), default=None, help="Dask LocalCluster workers")
    args = ap.parse_args(argv)
    names = [c.strip() for c in args.controllers.split(",") if c.strip()]
    try:
        unknown = [n for n in names if n not in SPACES]
        if unknown or not names:
            raise ValueError(f"unknown controller(s) {unknown}; tunable: {', '.join(SPACES)}")
        suite = load_suite(args.suite)
    except (ValueError, SuiteError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    from halfcar_env.util.distributed import dask_client

    with dask_client(workers=args.workers) as client:
        written = tune(names, suite, Path(args.out), client=client, log=sys.stdout)
    print("wrote " + ", ".join(str(p) for p in written.values()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
