"""Core speed: evaluate_designs vs scipy.signal.lsim, spectral vs time domain, road synthesis,
and the nonlinear car (bump stops, lift-off, rebound damping, progressive springs) against
the linear one in both Newmark drivers (population and control).

Run:  .venv/bin/python benchmarks/bench_core.py

Every figure is a ratio against a baseline measured side by side in this process,
because the machine is shared and noisy. Each timing is the best of several repeats.
On a machine loaded by other CPU-bound processes, ``NUMBA_NUM_THREADS=1`` gives the
per-core ratios: a short parallel call (the spectral oracle's, about 0.3 ms of work)
can otherwise wait whole scheduler slices for its second thread.
"""

from __future__ import annotations

import argparse
import time
import tracemalloc
from collections.abc import Callable

import numpy as np
from scipy import signal

import halfcar_env as hc


def best_of(fn: Callable[[], object], repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def lsim_objectives(design: np.ndarray, inputs: hc.RoadInputs, params: hc.VehicleParams) -> np.ndarray:
    """The same model and road through scipy.signal.lsim (the named baseline)."""
    A, _, B_w = hc.state_space(design, params)
    C = np.zeros((3, 10))
    D = np.zeros((3, 4))
    C[0], D[0] = A[5], B_w[5]  # seat acceleration = row 0 of M^-1 (F - C v - K z)
    C[1, 3], D[1, 0] = 1.0, -1.0  # z_tf - z_Rf
    C[2, 4], D[2, 2] = 1.0, -1.0  # z_tr - z_Rr
    u = np.stack([inputs.z_front, inputs.zd_front, inputs.z_rear, inputs.zd_rear], axis=1)
    x0 = np.r_[inputs.z_front[0] * np.array([1.0, 1.0, 0.0, 1.0, 1.0]), np.zeros(5)]
    _, y, _ = signal.lsim((A, np.zeros((10, 4)) + B_w, C, D), u, inputs.t, X0=x0)
    return np.sqrt(np.mean(y**2, axis=0))


def numpy_newmark_objectives(design: np.ndarray, inputs: hc.RoadInputs, params: hc.VehicleParams, n_steps: int) -> None:
    """A straightforward per-design NumPy Newmark loop (for scale), n_steps steps."""
    M, C, K = hc.mass_matrix(params), hc.damping_matrix(design, params)[0], hc.stiffness_matrix(design, params)[0]
    dt = inputs.dt
    F = hc.road_forcing(inputs.z_front, inputs.zd_front, inputs.z_rear, inputs.zd_rear, params)
    K_hat_inv = np.linalg.inv(K + 2.0 / dt * C + 4.0 / dt**2 * M)
    x = np.zeros(5)
    v = np.zeros(5)
    a = np.zeros(5)
    for k in range(1, n_steps):
        R = F[k] + M @ (4 / dt**2 * x + 4 / dt * v + a) + C @ (2 / dt * x + v)
        x_new = K_hat_inv @ R
        a_new = 4 / dt**2 * (x_new - x) - 4 / dt * v - a
        v = v + dt / 2 * (a + a_new)
        x, a = x_new, a_new


#: Every nonlinear element on, sized to act on the paper's road (bump stops at 2 cm).
NONLINEAR = hc.VehicleParams(tire_liftoff=True, bump_stop_travel=0.02, bump_stop_stiffness=2e5,
                             damper_rebound_ratio=2.0, spring_progressive=5e7)  # fmt: skip


def control_step_time(params: hc.VehicleParams, n: int, steps: int = 100) -> Callable[[], object]:
    """A callable running ``steps`` control steps of ``n`` lanes (the env's kernel) on the paper road."""
    from halfcar_env.envs.config import EnvConfig
    from halfcar_env.kernels.backend import equilibrium

    cfg = EnvConfig.from_kwargs(params=params, road_seed=0)
    batch = cfg.make_batch(n)
    lanes = np.arange(n)
    batch.load_iso_roads(lanes, [0], cfg.road_classes, cfg.segment_length, cfg.speed, cfg.dt, cfg.params.wheelbase,
                         shared=True)  # fmt: skip
    S0 = equilibrium(np.array(cfg.passive_design), params, batch.road_start(lanes))
    actions = np.zeros((n, 2))

    def run() -> None:
        batch.reset(lanes, S0)
        for _ in range(steps):
            batch.step(actions)

    run()  # compile
    return run


def nonlinear_ratios(X: np.ndarray, road: hc.Road, repeats: int) -> tuple[float, float, float, float]:
    """(population: linear s, nonlinear s; control: linear s, nonlinear s), best of interleaved repeats."""
    speed, dt = hc.PAPER_SPEED, 1e-3
    hc.evaluate_designs(X, road, speed, dt, NONLINEAR)  # compile
    runs = [lambda: hc.evaluate_designs(X, road, speed, dt), lambda: hc.evaluate_designs(X, road, speed, dt, NONLINEAR),
            control_step_time(hc.VehicleParams(), 256), control_step_time(NONLINEAR, 256)]  # fmt: skip
    best = [np.inf] * 4
    for _ in range(repeats):
        for j, fn in enumerate(runs):
            best[j] = min(best[j], best_of(fn, 1))
    return best[0], best[1], best[2], best[3]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pop", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--lsim-designs", type=int, default=3)
    args = ap.parse_args()

    params = hc.VehicleParams()
    road = hc.Road.iso8608("ABC", segment_length=100.0, seed=0)
    rng = np.random.default_rng(0)
    X = hc.DESIGN_LOWER + rng.random((args.pop, 6)) * (hc.DESIGN_UPPER - hc.DESIGN_LOWER)
    speed, dt = hc.PAPER_SPEED, 1e-3
    hc.evaluate_designs(X, road, speed, dt)  # compile
    hc.spectral_objectives(X, "C", speed)
    inputs = road.sample(speed, dt, params.wheelbase)
    n_steps = inputs.t.size

    def cold() -> None:  # road sampling included: clear the per-road cache first
        road._cache.clear()
        hc.evaluate_designs(X, road, speed, dt)

    t_warm = best_of(lambda: hc.evaluate_designs(X, road, speed, dt), args.repeats) / args.pop
    t_cold = best_of(cold, args.repeats) / args.pop
    t_lsim = best_of(lambda: [lsim_objectives(x, inputs, params) for x in X[: args.lsim_designs]], 3) / args.lsim_designs
    n_np = 2000
    t_np = best_of(lambda: numpy_newmark_objectives(X[0], inputs, params, n_np), 2) * n_steps / n_np
    t_spec = best_of(lambda: hc.spectral_objectives(X, "C", speed), args.repeats) / args.pop  # resonance grid
    t_spec_uniform = best_of(lambda: hc.spectral_objectives(X, "C", speed, panels=48, order=6), args.repeats) / args.pop
    t_road = best_of(lambda: hc.Road.iso8608("ABC", segment_length=100.0, seed=1), args.repeats)
    p_lin, p_nl, c_lin, c_nl = nonlinear_ratios(X, road, args.repeats)

    # the lsim baseline computes the same objectives
    F = hc.evaluate_designs(X[:2], road, speed, dt)
    L = np.array([lsim_objectives(x, inputs, params) for x in X[:2]])
    agree = float(np.abs(F / L - 1).max())

    tracemalloc.start()
    hc.evaluate_designs(X, road, speed, dt)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()

    print(f"population {args.pop} designs x {n_steps} steps (paper A->B->C road, dt = 1 ms)")
    print(f"  evaluate_designs            {t_warm * 1e6:8.1f} us/design  {n_steps / t_warm / 1e6:7.1f} M design-steps/s")
    print(f"  ... with road sampling      {t_cold * 1e6:8.1f} us/design  {n_steps / t_cold / 1e6:7.1f} M design-steps/s")
    print(f"  scipy.signal.lsim           {t_lsim * 1e6:8.1f} us/design  {n_steps / t_lsim / 1e6:7.2f} M steps/s")
    print(f"  per-design NumPy Newmark    {t_np * 1e6:8.1f} us/design  {n_steps / t_np / 1e6:7.2f} M steps/s")
    print(f"  spectral_objectives         {t_spec * 1e6:8.1f} us/design  (default: resonance grid, <= 1e-4 relative)")
    print(f"  ... uniform 48 x 6 ln n     {t_spec_uniform * 1e6:8.1f} us/design  (the old default, <= 1.4 % off)")
    print(f"RATIO evaluate_designs vs lsim (per design, road sampling included): {t_lsim / t_cold:7.0f}x  (target >= 500x, aim 1000x)")
    print(f"RATIO evaluate_designs vs lsim (per design, cached road samples):    {t_lsim / t_warm:7.0f}x")
    print(f"RATIO spectral_objectives vs evaluate_designs (per design):          {t_cold / t_spec:7.1f}x  (target >= 20x)")
    print(f"RATIO spectral_objectives, resonance grid vs uniform 48 x 6:         {t_spec_uniform / t_spec:7.2f}x")
    print(f"lsim and the kernel agree on f1-f3 within {agree:.1e} (relative)")
    print(f"peak traced memory of evaluate_designs({args.pop}): {peak / 1e6:.2f} MB (no time histories)")
    print(f"road synthesis, paper A->B->C 300 m road: {t_road * 1e3:.2f} ms")
    print("nonlinear car (lift-off, bump stops, rebound damping, progressive springs) vs the linear one:")
    print(f"RATIO nonlinear vs linear speed, population driver ({args.pop} designs): {p_lin / p_nl:5.2f}x  (target >= 0.5x)")
    print(f"RATIO nonlinear vs linear speed, control driver (256 lanes x 100 steps): {c_lin / c_nl:5.2f}x  (target >= 0.5x)")


if __name__ == "__main__":
    main()
