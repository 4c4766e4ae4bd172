"""Active against passive on the paper's axes: ``python -m baselines.pareto``.

    python -m baselines.pareto --study out/quick \
        --policies passive,skyhook,hybrid,lqr,lqr-preview,mpc,ppo:results/standard/models/ppo-seed0 \
        --lqr-sweep 24 --out out/quick/pareto

It reads a finished NSGA-II study (``nsga2_study``: ``study.json``, ``front.csv``,
``extremes.csv``, ``result.json``), rebuilds its road exactly as the study did
(:func:`nsga2_study.problem.design_env`), and drives every policy through
``HalfCarRoad-v0`` in control mode on that road, at the study's speed and Newmark
step ``dt``. The objectives are the paper's, eqs. (22)-(24), over the study's samples:

    f1 = sqrt(1/N sum_k a_seat(t_k)^2),  f2 = sqrt(1/N sum_k (z_tf - z_Rf)^2),
    f3 = sqrt(1/N sum_k (z_tr - z_Rr)^2),    t_k = k dt, k = 0 .. N - 1

so they sit on the same axes as ``front.csv``. How every sample is covered:

* the env runs with ``control_dt = dt`` (one Newmark step per env step) and
  ``road_precision="float64"`` (its road tables hold the study's float64 road inputs);
  a policy acts every ``m = hold / dt`` steps and its action is held in between
  (zero-order hold: the same substeps as an env at ``control_dt = hold``), so the
  tail of the road after the last whole control interval is driven too;
* the env's per-step means of the squared signals are sums over one sample each; the
  sample at t = 0 (the rest state in static equilibrium, which the env's steps do not
  report) is added from :func:`halfcar_env.model.equilibrium_state`, as the study's
  ``simulate.prepare`` does. The passive centre design driven this way reproduces
  ``hc.evaluate_designs`` to ~1e-12 (tested to 1e-9).

The controllers see ``control_dt = hold`` in their context (``--control-dt``, default
the env's 0.01 s at which the classical gains were tuned); a learned policy holds its
training env's ``control_dt``. A learned policy runs only at the speed and ``dt`` it
was trained at (its ``config.json``): anything else is a one-line error, not a
silently extrapolated point.

``--lqr-sweep N`` traces an active front: N discrete LQRs (:class:`baselines.lqr.LQR`
on the full state, road predicted) whose seat-acceleration, front and rear
tire-deflection weights spread over the simplex (:func:`sweep_weightings`), on top of
the centre design and of the study's knee design (``--sweep-designs``). Hypervolumes
use the study's units and reference point (:mod:`nsga2_study.study`: objectives
divided by DEFAULT_DESIGN's, reference (4, 4, 4); pymoo's ``HV``).

Outputs (one file set, :func:`halfcar_env.util.io.write_file_set`; an existing set
is kept unless ``--overwrite``): ``pareto.csv``, ``pareto.json``, ``pareto.md`` and
the figures of :mod:`baselines.pareto_report`. Exit status: 0 ok, 2 bad input
(nothing written), 1 failure while running (nothing written).
"""

from __future__ import annotations

import json
import math
import shutil
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, NamedTuple

import control
import numpy as np
from numpy.typing import NDArray
from pymoo.indicators.hv import HV
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

import halfcar_env as hc
from halfcar_env import ENV_ID
from halfcar_env.envs.config import EnvConfig
from halfcar_env.model import equilibrium_state
from halfcar_env.road import DEFAULT_BAND
from halfcar_env.util.cli import OneLineArgumentParser, int_option
from halfcar_env.util.io import OutputDirectoryError, check_output_path, read_csv, remove_leftovers, write_file_set
from halfcar_env.util.lock import OutputLock, OutputLockedError
from halfcar_env.util.validate import integer, real
from nsga2_study.checkpoint import STUDY_NAME, CheckpointError, read_study_file
from nsga2_study.problem import StudySettings, design_env
from nsga2_study.report import DESIGN_HEADER, OBJECTIVE_HEADER

from .controllers import ControlContext, Controller, Passive, tuned_gains, tuning_mode
from .discrete import augmented_system, predicted_road, sample_plant
from .lqr import LQR, DLQRGains, LQRWeights, _cost, _outputs, _plant
from .policies import LearnedPolicy, PolicyError, SeedGroup, load_study_design, make_policies

__all__ = [
    "OUTPUT_FILES",
    "ParetoError",
    "ParetoResult",
    "Point",
    "Study",
    "SweepLQR",
    "SweepWeighting",
    "evaluate_policy",
    "hypervolume",
    "load_study",
    "main",
    "non_dominated",
    "run_pareto",
    "sweep_weightings",
]

PROG = "python -m baselines.pareto"
#: Files of one result set (figures: baselines.pareto_report.FIGURE_NAMES).
OUTPUT_FILES = ("pareto.csv", "pareto.json", "pareto.md", "pareto_f1_f2.png", "pareto_f1_f3.png", "pareto_3d.png",
                "pareto_hv.png")  # fmt: skip
DEFAULT_POLICIES = "passive,skyhook,groundhook,hybrid,lqr,lqr-preview"
#: Spread of the sweep's weights: each of seat, front tire, rear tire weight spans 10^(+-SWEEP_DECADES/2) x base.
SWEEP_DECADES = 3.0
SWEEP_RANGE = (3, 500)  # --lqr-sweep N: enough to span three objectives, few enough to run
SWEEP_DESIGNS = ("centre", "knee")
#: Largest relative difference tolerated between the passive centre through the env and evaluate_designs.
PASSIVE_TOLERANCE = 1e-9
#: A study's files this module reads (finished study: result.json exists).
STUDY_FILES = (STUDY_NAME, "front.csv", "extremes.csv", "result.json")


class ParetoError(ValueError):
    """Bad input (the message says what and how to fix it)."""


# ---------------------------------------------------------------------- the study


@dataclass(frozen=True)
class Study:
    """A finished NSGA-II study as read from its directory (objectives [m/s^2, m, m])."""

    path: Path
    settings: StudySettings
    front_X: NDArray[np.float64]  # (n, 6) designs of front.csv, eq. (19) [N/m, N s/m]
    front_F: NDArray[np.float64]  # (n, 3) f1-f3 of front.csv
    knee: NDArray[np.float64]  # (6,) the knee design of extremes.csv
    scale: NDArray[np.float64]  # (3,) the HV units: f of DEFAULT_DESIGN on the study's road
    reference: float  # HV reference point (each objective) in those units
    hv_archive: float  # the study's own final (archive) hypervolume, result.json
    road: hc.Road

    @property
    def hold_default(self) -> float:
        return float(EnvConfig().control_dt)


def load_study(path: str | Path) -> Study:
    """Read the study in ``path`` (ParetoError with a one-line reason if it is not a finished one)."""
    p = Path(path)
    if not p.is_dir():
        raise ParetoError(f"--study {p}: no such directory (run python -m nsga2_study run --out {p} first)")
    missing = [n for n in STUDY_FILES if not (p / n).is_file()]
    if missing:
        what = "no NSGA-II study" if (STUDY_NAME in missing) else "an unfinished NSGA-II study"
        raise ParetoError(f"--study {p} holds {what} (missing {', '.join(missing)}); run or finish "
                          f"python -m nsga2_study run --out {p}")  # fmt: skip
    try:
        settings = read_study_file(p / STUDY_NAME)
        header, data = read_csv(p / "front.csv")
        result = json.loads((p / "result.json").read_text(encoding="utf-8"))
        scale = np.asarray(result["hv_scale"], dtype=np.float64)
        reference = float(result["hv_reference"])
        hv_archive = float(result["hypervolume"])
        knee = load_study_design(p, "knee")
    except (CheckpointError, PolicyError, OSError, ValueError, KeyError, TypeError) as exc:
        raise ParetoError(f"--study {p}: cannot read the study: {exc}") from None
    if tuple(header) != (*DESIGN_HEADER, *OBJECTIVE_HEADER) or data.shape[0] == 0 or scale.shape != (3,):
        raise ParetoError(f"--study {p}: front.csv or result.json is not in nsga2_study's format")
    try:
        same = StudySettings.from_dict(result["settings"]) == settings
    except (KeyError, TypeError, ValueError):
        same = False
    if not same:
        raise ParetoError(f"--study {p}: result.json and study.json disagree on the settings (a study was "
                          f"restarted there); rerun the study")  # fmt: skip
    run_in = float(getattr(settings, "run_in", 0.0))
    if run_in > 0.0:
        raise ParetoError(f"--study {p} ran with run_in = {run_in:g} m; control episodes start at rest at x = 0, so "
                          f"only a study with run_in 0 (the paper's start) can be compared")  # fmt: skip
    road = design_env(settings.env).road  # the study's road, built exactly as the study built it
    return Study(p, settings, data[:, :6].copy(), data[:, 6:9].copy(), knee, scale, reference, hv_archive, road)


# ---------------------------------------------------------------------- evaluation


class Objectives(NamedTuple):
    """One policy's run over the study's road."""

    f: NDArray[np.float64]  # (3,) f1 [m/s^2], f2 [m], f3 [m], eqs. (22)-(24)
    power: float  # [W] mean over the Newmark samples of the positive actuator power (regeneration not credited)
    power_net: float  # [W] mean actuator power, negative = dissipated
    samples: int  # N: samples t_k = k dt, k = 0 .. N - 1


@dataclass(frozen=True)
class Point:
    """A policy's point on the paper's axes (a row of pareto.csv)."""

    policy: str
    kind: str  # "passive", "policy", "learned" or "sweep"
    actuator: str
    design: str  # the passive design under the actuator: "centre", "knee" or "custom"
    f: tuple[float, float, float]  # [m/s^2, m, m]
    power: float  # [W] mean positive actuator power
    power_net: float  # [W]
    dominated_by_passive_front: bool
    weighting: tuple[float, float, float] | None = None  # sweep: multipliers of the seat, front, rear tire weights

    def normalised(self, scale: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(self.f) / scale


def _env(kwargs: Mapping[str, Any]) -> Any:
    import gymnasium as gym

    return gym.make(ENV_ID, **kwargs)


def _hold(ctrl: Controller, study: Study, control_dt: float) -> float:
    """The policy's control interval [s]: a learned policy's own, else ``control_dt``."""
    if isinstance(ctrl, LearnedPolicy):
        kw = ctrl.train_env_kwargs
        defaults = EnvConfig()
        trained = (float(kw.get("speed", defaults.speed)), float(kw.get("dt", defaults.dt)))
        if "speed_profile" in kw or not (math.isclose(trained[0], study.settings.speed, rel_tol=1e-12)
                                         and math.isclose(trained[1], study.settings.dt, rel_tol=1e-12)):  # fmt: skip
            raise ParetoError(f"{ctrl.name} was trained at {trained[0]:g} m/s with dt = {trained[1]:g} s, the study in "
                              f"{study.path} runs at {study.settings.speed:g} m/s with dt = {study.settings.dt:g} s: "
                              f"a learned policy is only evaluated where it was trained")  # fmt: skip
        if ctrl.config.get("env_wrapper"):
            raise ParetoError(f"{ctrl.name} was trained with the env wrapper {ctrl.config['env_wrapper']!r}, which "
                              f"this tool cannot reproduce at one Newmark step per env step")  # fmt: skip
        return float(ctrl.required_env().get("control_dt", defaults.control_dt))
    return control_dt


def env_kwargs(ctrl: Controller, study: Study, actuator: str, design: NDArray[np.float64] | None) -> dict[str, Any]:
    """Env options for ``ctrl`` on the study's road: one Newmark step per env step, float64 road tables."""
    s = study.settings
    kw: dict[str, Any] = {}
    if isinstance(ctrl, LearnedPolicy):
        kw.update(ctrl.required_env())
    kw.update(mode="control", actuator=actuator, road_classes=s.road_classes, segment_length=s.segment_length,
              road_seed=s.road_seed, speed=s.speed, dt=s.dt, control_dt=s.dt, road_precision="float64")  # fmt: skip
    if ctrl.observation is not None:
        kw["observation"] = ctrl.observation
    kw.update(ctrl.env_overrides)
    if design is not None:
        kw["passive_design"] = tuple(float(v) for v in design)
    return kw


def evaluate_policy(ctrl: Controller, study: Study, *, actuator: str = "active", design: NDArray[np.float64] | None = None,
                    control_dt: float | None = None) -> Objectives:  # fmt: skip
    """f1-f3 (eqs. 22-24) and actuator power of ``ctrl`` over the study's road, every Newmark sample.

    ``design`` (6 values, eq. 19) is the passive suspension under the actuator (None:
    the env's default, the centre of the box, or the controller's own override);
    ``control_dt`` [s] the interval the controller acts at (None: the env's default).
    """
    hold = _hold(ctrl, study, study.hold_default if control_dt is None else control_dt)
    dt = study.settings.dt
    m = round(hold / dt)
    if m < 1 or abs(m * dt - hold) > 1e-9 * hold:
        raise ParetoError(f"{ctrl.name}: its control interval {hold:g} s is not an integer multiple of the study's "
                          f"dt = {dt:g} s")  # fmt: skip
    env = ctrl.wrap_env(_env(env_kwargs(ctrl, study, actuator, design)))
    try:
        obs, info = env.reset(seed=study.settings.road_seed, options={"road": study.road, "speed": study.settings.speed})
        ctx = ControlContext.from_env(env)
        cfg = ctx.config
        ctrl.reset(replace(ctx, config=replace(cfg, control_dt=hold)))  # the controller acts every `hold` seconds
        # sample 0: at rest in static equilibrium on the road at t = 0 (as simulate.prepare starts the study)
        z0 = study.road.sample(study.settings.speed, dt, cfg.params.wheelbase)
        S0 = equilibrium_state(np.array(cfg.passive_design)[None], cfg.params, float(z0.z_front[0]),
                               float(z0.zd_front[0]), float(z0.z_rear[0]), float(z0.zd_rear[0]))[:, 0]  # fmt: skip
        if not np.array_equal(S0[:10], np.asarray(info["state"])):
            raise RuntimeError("the env's start state differs from the static equilibrium of the study")
        sums = np.array([S0[10] ** 2, (S0[3] - z0.z_front[0]) ** 2, (S0[4] - z0.z_rear[0]) ** 2])
        power = power_pos = 0.0
        n, k, done = 1, 0, False
        action = np.zeros(2)
        while not done:
            if k % m == 0:
                action = np.asarray(ctrl.act(obs, info), dtype=np.float64)
            obs, _, terminated, truncated, info = env.step(action)
            sums -= info["reward_vector"]  # -(means over the step's one substep of a_seat^2, e_f^2, e_r^2)
            p = float(info["actuator_power"])
            power += p
            power_pos += max(p, 0.0)
            n, k = n + 1, k + 1
            done = bool(terminated or truncated)
    finally:
        env.close()
    if n != z0.t.shape[0]:
        raise RuntimeError(f"{ctrl.name}: drove {n} samples, the study has {z0.t.shape[0]}")
    f = np.sqrt(sums / n)  # eqs. (22)-(24): RMS over all samples, t = 0 included
    if not np.all(np.isfinite(f)):
        raise FloatingPointError(f"{ctrl.name}: non-finite objectives")
    return Objectives(f, power_pos / (n - 1), power / (n - 1), n)


# ---------------------------------------------------------------------- the LQR sweep


@dataclass(frozen=True)
class SweepWeighting:
    """Multipliers [-] of the LQR's seat-acceleration and front/rear tire-deflection weights."""

    seat_acc: float
    tire_front: float
    tire_rear: float

    def as_tuple(self) -> tuple[float, float, float]:
        return (self.seat_acc, self.tire_front, self.tire_rear)


def sweep_weightings(n: int) -> list[SweepWeighting]:
    """``n`` weightings spread over the objectives: pymoo's Riesz-energy directions on the simplex.

    Direction lambda (sum 1) becomes the multipliers 10^(SWEEP_DECADES (lambda - 1/3)):
    the centre of the simplex is the base weighting, a corner puts 10^(2/3 x 3) = 100x on
    one objective and 10^-1 on the others. Deterministic (fixed seed).
    """
    from pymoo.util.ref_dirs import get_reference_directions

    n = integer("--lqr-sweep", n, low=SWEEP_RANGE[0], high=SWEEP_RANGE[1])
    dirs = np.asarray(get_reference_directions("energy", 3, n, seed=1), dtype=np.float64)
    dirs = dirs[np.lexsort((dirs[:, 2], dirs[:, 1], dirs[:, 0]))]
    mult = 10.0 ** (SWEEP_DECADES * (dirs - 1.0 / 3.0))
    return [SweepWeighting(*(float(f"{v:.3g}") for v in row)) for row in mult]  # 3 digits: readable, reproducible


class SweepLQR(LQR):
    """:class:`baselines.lqr.LQR` with separate front and rear tire-deflection weights.

    The base weights are the tuned ones of ``lqr`` (``baselines/tuned/lqr.yaml``); the
    weighting multiplies q_a, and q_t per wheel, of eq. (L1). Designed exactly as
    ``lqr.design_dlqr`` does (plant and cost sampled at the control step, the road
    predicted, the rate-penalised augmented system, ``control.dlqr``), only the two
    tire weights of the cost differ.
    """

    def __init__(self, weighting: SweepWeighting, name: str) -> None:
        super().__init__(name=name)
        self.weighting = weighting

    def reset(self, context: ControlContext | None = None) -> None:
        Controller.reset(self, context)
        ctx = self.context
        if ctx.config.actuator != "active":
            raise ValueError(f"{self.name}: the sweep designs force actuators (actuator='active')")
        base = LQRWeights(**tuned_gains("lqr", tuning_mode("active")))
        self.weights = replace(base, seat_acc=base.seat_acc * self.weighting.seat_acc)
        self.gains = _split_dlqr(ctx, self.weights, self.weighting.tire_front, self.weighting.tire_rear)
        self.u_prev = np.zeros(2)


def _split_dlqr(ctx: ControlContext, w: LQRWeights, front: float, rear: float) -> DLQRGains:
    """dLQR of lqr._dlqr_cached (no preview) with the tire weights multiplied per wheel."""
    cfg = ctx.config
    lag = float(cfg.actuator_lag)
    h = float(cfg.control_dt)
    A, B, G = _plant(np.asarray(cfg.passive_design), cfg.params, lag)
    C, D = _outputs(A, cfg.params, lag > 0.0)
    qy, r = _cost(w, lag > 0.0)
    qy = qy.copy()
    qy[1] *= front  # (z_tf - z_Rf)^2, eq. (23)'s signal
    qy[2] *= rear  # (z_tr - z_Rr)^2, eq. (24)'s signal
    plant = sample_plant(A, B, G, C, D, qy, r, h)
    alpha = 2.0 * np.pi * DEFAULT_BAND[0] * ctx.speed  # the ISO road model of lqr.py
    road = predicted_road(alpha, h)
    sys_ = augmented_system(plant, road, w.force_rate / (w.force_rate_scale**2 * h))
    K, P, _ = control.dlqr(sys_.A, sys_.B, sys_.Q, sys_.R, sys_.N, method="scipy")
    return DLQRGains(K=np.asarray(K), P=np.asarray(P), system=sys_, plant=plant, road=road, speed=ctx.speed,
                     alpha=alpha)  # fmt: skip


# ---------------------------------------------------------------------- fronts and hypervolume


def non_dominated(F: NDArray[np.float64]) -> NDArray[np.int64]:
    """Indices of the non-dominated rows of F (pymoo's non-dominated sorting, first front)."""
    if len(F) == 0:
        return np.zeros(0, dtype=np.int64)
    return np.sort(np.asarray(NonDominatedSorting().do(np.asarray(F, dtype=np.float64), only_non_dominated_front=True),
                              dtype=np.int64))  # fmt: skip


def dominated_by(front: NDArray[np.float64], f: NDArray[np.float64]) -> bool:
    """Whether some row of ``front`` dominates ``f`` (<= in every objective, < in one)."""
    return bool(np.any(np.all(front <= f, axis=1) & np.any(front < f, axis=1)))


def hypervolume(F: NDArray[np.float64], study: Study) -> float:
    """HV of objectives F [m/s^2, m, m] in the study's units and reference point (nsga2_study.study)."""
    if len(F) == 0:
        return 0.0
    return float(HV(ref_point=np.full(3, study.reference))(np.asarray(F, dtype=np.float64) / study.scale))


# ---------------------------------------------------------------------- the run


@dataclass(frozen=True)
class ParetoResult:
    """Everything pareto.csv/json/md and the figures show."""

    study: Study
    points: tuple[Point, ...]
    hv_passive: float  # HV of front.csv
    hv_active: float  # HV of the active front (non-dominated active points)
    hv_union: float  # HV of front.csv together with the active points
    active_front: tuple[int, ...]  # indices into points
    passive_check: float  # max relative difference, passive centre through the env vs evaluate_designs
    seconds: float


class _Job(NamedTuple):
    label: str
    kind: str
    ctrl: Controller
    actuator: str
    where: str  # the passive design's name
    design: NDArray[np.float64] | None = None  # (6,) None: the env's or the controller's own
    weighting: SweepWeighting | None = None


def _point(study: Study, name: str, kind: str, design_name: str, actuator: str, res: Objectives,
                   weighting: SweepWeighting | None = None) -> Point:  # fmt: skip
    return Point(name, kind, actuator, design_name, (float(res.f[0]), float(res.f[1]), float(res.f[2])), res.power,
                 res.power_net, dominated_by(study.front_F, res.f), None if weighting is None else weighting.as_tuple())


def run_pareto(study: Study, controllers: Sequence[Controller], *, actuators: Sequence[str] = ("active",),
               lqr_sweep: int = 0, sweep_designs: Sequence[str] = SWEEP_DESIGNS, control_dt: float | None = None,
               progress: bool = False) -> ParetoResult:  # fmt: skip
    """Evaluate the controllers (and the sweep) on the study's road; nothing is written."""
    t0 = time.perf_counter()
    jobs: list[_Job] = []
    names = {c.name for c in controllers}
    if "passive" not in names:
        controllers = [Passive(), *controllers]
    for c in controllers:
        members = [m for _, m in c.members] if isinstance(c, SeedGroup) else [c]
        for mem in members:
            learned = isinstance(mem, LearnedPolicy)
            kind = "passive" if isinstance(mem, Passive) else "learned" if learned else "policy"
            where = "centre" if getattr(mem, "design", None) is None else "custom"
            for act in (mem.actuators[:1] if learned else [a for a in actuators if a in mem.actuators]):
                if kind == "passive" and act != "active":
                    continue  # the passive car has no actuator
                label = mem.name if act == "active" or learned else f"{mem.name} [semi]"
                jobs.append(_Job(label, kind, mem, act, where))
    designs = {"centre": np.array(hc.DEFAULT_DESIGN), "knee": study.knee}
    if lqr_sweep:
        for dname in sweep_designs:
            for i, w in enumerate(sweep_weightings(lqr_sweep)):
                name = f"lqr-sweep-{dname}-{i:02d}"
                jobs.append(_Job(name, "sweep", SweepLQR(w, name), "active", dname, designs[dname], w))
        # the passive design the sweep sits on, as a reference point
        if "knee" in sweep_designs:
            jobs.append(_Job("passive-knee", "passive", Passive(study.knee, "passive-knee"), "active", "knee"))
    for job in jobs:  # every learned policy must fit before anything runs
        _hold(job.ctrl, study, study.hold_default if control_dt is None else control_dt)
    bar = None
    if progress:
        from tqdm import tqdm  # type: ignore[import-untyped, unused-ignore]

        bar = tqdm(total=len(jobs), desc="pareto", unit="policy", file=sys.stderr)
    points: list[Point] = []
    check = math.nan
    try:
        for job in jobs:
            res = evaluate_policy(job.ctrl, study, actuator=job.actuator, design=job.design, control_dt=control_dt)
            points.append(_point(study, job.label, job.kind, job.where, job.actuator, res, job.weighting))
            if job.label == "passive":
                check = float(np.max(np.abs(res.f / study.scale - 1.0)))
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    active = [i for i, p in enumerate(points) if p.kind != "passive"]
    F_act = np.array([points[i].f for i in active]).reshape(-1, 3)
    front_idx = tuple(active[j] for j in non_dominated(F_act))
    F_front = np.array([points[i].f for i in front_idx]).reshape(-1, 3)
    return ParetoResult(
        study=study, points=tuple(points), hv_passive=hypervolume(study.front_F, study),
        hv_active=hypervolume(F_front, study), hv_union=hypervolume(np.vstack([study.front_F, F_front]), study),
        active_front=front_idx, passive_check=check, seconds=time.perf_counter() - t0,
    )  # fmt: skip


# ---------------------------------------------------------------------- CLI


def _check_out(out: Path, overwrite: bool) -> None:
    try:
        check_output_path(out)
    except OutputDirectoryError as exc:
        raise ParetoError(f"--out: {exc}") from None
    existing = [n for n in OUTPUT_FILES if (out / n).exists()]
    if existing and not overwrite:
        raise ParetoError(f"--out {out} already holds a pareto result ({', '.join(existing)}); pass --overwrite to "
                          f"replace it, or choose another --out")  # fmt: skip


def _list(text: str, flag: str, allowed: Sequence[str]) -> list[str]:
    items = [t.strip() for t in text.split(",") if t.strip()]
    bad = [t for t in items if t not in allowed]
    if not items or bad or len(set(items)) != len(items):
        raise ParetoError(f"{flag} takes distinct items of {', '.join(allowed)}, got {text!r}")
    return items


def build_parser() -> OneLineArgumentParser:
    ap = OneLineArgumentParser(
        prog=PROG,
        description="Drive controllers on a finished NSGA-II study's road and set them beside its passive Pareto front.",
        epilog="policies: as for baselines.leaderboard (passive, skyhook, groundhook, hybrid, lqr, lqr-preview, mpc, "
        "lqr-ct, ppo:PATH, sac:PATH, td3:PATH, nsga2-knee:PATH). SB3 models are pickles: trusted files only. "
        "Exit status: 0 ok, 2 bad input, 1 failure while running (no files written either way).",
    )  # fmt: skip
    ap.add_argument("--study", required=True, metavar="DIR", help="a finished python -m nsga2_study run output")
    ap.add_argument("--policies", default=DEFAULT_POLICIES, help=f"comma-separated policy specs (default {DEFAULT_POLICIES})")
    ap.add_argument("--lqr-sweep", type=int_option("--lqr-sweep", SWEEP_RANGE[0], SWEEP_RANGE[1]), default=None,
                    metavar="N", help="trace an active front with N LQR weightings per sweep design")
    ap.add_argument("--sweep-designs", default="centre,knee", help="passive designs under the sweep: centre, knee")
    ap.add_argument("--actuators", default="active", help="actuator modes of the classical policies: active, semi_active")
    ap.add_argument("--control-dt", type=float, default=None, metavar="S",
                    help="control interval of the classical policies [s] (default the env's 0.01; a multiple of dt)")
    ap.add_argument("--out", default=None, metavar="DIR", help="output directory (default STUDY/pareto)")
    ap.add_argument("--overwrite", action="store_true", help="replace a result set already in --out")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point; returns the exit status."""
    from . import pareto_report

    args = build_parser().parse_args(argv)
    t0 = time.perf_counter()
    try:
        actuators = _list(args.actuators, "--actuators", ("active", "semi_active"))
        designs = _list(args.sweep_designs, "--sweep-designs", SWEEP_DESIGNS)
        study = load_study(args.study)
        control_dt = None
        if args.control_dt is not None:
            control_dt = real("--control-dt", args.control_dt)
            EnvConfig.from_kwargs(dt=study.settings.dt, control_dt=control_dt, speed=study.settings.speed)
        controllers = make_policies(args.policies)
        out = Path(args.out) if args.out else study.path / "pareto"
        _check_out(out, args.overwrite)
        for c in controllers:  # a learned policy must fit the study before anything runs
            for mem in ([m for _, m in c.members] if isinstance(c, SeedGroup) else [c]):
                _hold(mem, study, control_dt or study.hold_default)
    except (ParetoError, PolicyError, ValueError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    created = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
        with OutputLock(out, "pareto"):
            remove_leftovers(out)
            _check_out(out, args.overwrite)  # again, now that no other run can change it
            result = run_pareto(study, controllers, actuators=actuators, lqr_sweep=args.lqr_sweep or 0,
                                sweep_designs=designs, control_dt=control_dt, progress=not args.no_progress)  # fmt: skip
            files = pareto_report.render(result)
            write_file_set(out, files, remove=OUTPUT_FILES)
    except (ParetoError, OutputLockedError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # report; a previous result set stays as it was
        print(f"{PROG}: error: no files written: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    finally:
        if created and out.exists() and not any(p.name in OUTPUT_FILES for p in out.iterdir()):
            shutil.rmtree(out, ignore_errors=True)
    gain = result.hv_active / result.hv_passive - 1.0
    print(f"hv_passive {result.hv_passive:.6f}, hv_active {result.hv_active:.6f} ({gain:+.1%}), "
          f"passive check {result.passive_check:.1e}; wrote {len(files)} files to {out} in "
          f"{time.perf_counter() - t0:.1f} s")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
