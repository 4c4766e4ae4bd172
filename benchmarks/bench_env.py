"""Side-by-side throughput of HalfCarRoad-v0 against Gymnasium's reference envs.

    .venv/bin/python benchmarks/bench_env.py [--rounds 5] [--num-envs 1024]

(a) single env: ``gym.make("HalfCarRoad-v0")`` vs ``gym.make("Pendulum-v1")`` steps/s,
    both including their resets at episode ends (HalfCarRoad: a new 300 m road,
    synthesised, every 1229 steps; Pendulum: every 200 steps). Target ratio >= 1.0.
(b) native vector env at N envs vs ``CartPoleVectorEnv`` at N envs, env-steps/s,
    both autoresetting. Reported three ways: steps between episode ends (the
    kernel path), whole episodes on a fixed road (``road_seed=0``: resets without
    synthesis) and whole episodes with a fresh road per sub-env and episode (the
    default; road synthesis, ~1 ms per road in road.py, then dominates).
    Target ratio >= 0.5.

Both sides of a ratio run in this process, interleaved round by round (the machine
may be shared); each figure is the median over rounds. Actions are pre-drawn.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np
from gymnasium.envs.classic_control.cartpole import CartPoleVectorEnv

import halfcar_env  # noqa: F401  (registers HalfCarRoad-v0)
from halfcar_env.envs.vector import HalfCarRoadVectorEnv


def run_single(env: gym.Env, actions: np.ndarray) -> tuple[float, int]:
    """Steps/s over len(actions) steps, resetting at episode ends; and the reset count."""
    env.reset(seed=0)
    resets = 0
    step = env.step
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = step(a)
        if terminated or truncated:
            env.reset()
            resets += 1
    return len(actions) / (time.perf_counter() - t0), resets


def run_vector(env: gym.vector.VectorEnv, actions: np.ndarray, n_steps: int) -> tuple[float, float]:
    """(env-steps/s over n_steps steps incl. autoresets, env-steps/s of the steps without a reset)."""
    env.reset(seed=0)
    n = env.num_envs
    step = env.step
    clean = 0.0
    clean_steps = 0
    t0 = time.perf_counter()
    for k in range(n_steps):
        t = time.perf_counter()
        _, _, terminated, truncated, _ = step(actions[k % len(actions)])
        dt = time.perf_counter() - t
        if not (terminated.any() or truncated.any()):
            clean += dt
            clean_steps += 1
    total = time.perf_counter() - t0
    return n * n_steps / total, (n * clean_steps / clean if clean_steps else float("nan"))


def interleave(rounds: int, fns: dict[str, Callable[[], float]]) -> dict[str, float]:
    samples: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(rounds):
        for k, fn in fns.items():
            samples[k].append(fn())
    return {k: statistics.median(v) for k, v in samples.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--num-envs", type=int, default=1024)
    args = ap.parse_args()
    rng = np.random.default_rng(0)

    # ---- (a) single env
    hc_env = gym.make("HalfCarRoad-v0")
    pend = gym.make("Pendulum-v1")
    n_single = 3 * 1229  # three HalfCarRoad episodes, 18 Pendulum episodes
    a_hc = rng.uniform(-1, 1, (n_single, 2)).astype(np.float32)
    a_pd = rng.uniform(-2, 2, (n_single, 1)).astype(np.float32)
    run_single(hc_env, a_hc[:2000])  # compile / warm up
    run_single(pend, a_pd[:2000])
    t = time.perf_counter()
    for _ in range(20):
        hc_env.reset()
    reset_ms = (time.perf_counter() - t) / 20 * 1e3
    res = interleave(args.rounds, {
        "halfcar": lambda: run_single(hc_env, a_hc)[0],
        "pendulum": lambda: run_single(pend, a_pd)[0],
    })  # fmt: skip
    print(f"(a) single env, {n_single} steps incl. resets, median of {args.rounds} rounds")
    print(f"    HalfCarRoad-v0 {res['halfcar']:10,.0f} steps/s   ({1e6 / res['halfcar']:.2f} us/step, reset {reset_ms:.2f} ms)")
    print(f"    Pendulum-v1    {res['pendulum']:10,.0f} steps/s   ({1e6 / res['pendulum']:.2f} us/step)")
    print(f"    ratio HalfCarRoad / Pendulum = {res['halfcar'] / res['pendulum']:.2f}   (target >= 1.0)")

    # ---- (b) vector env
    n = args.num_envs
    n_vec = 1229 * 2 + 20  # two HalfCarRoad episodes: each sub-env autoresets twice
    a_vec = rng.uniform(-1, 1, (64, n, 2)).astype(np.float32)
    a_cp = rng.integers(0, 2, (64, n)).astype(np.int64)
    fresh = HalfCarRoadVectorEnv(num_envs=n)
    fixed = HalfCarRoadVectorEnv(num_envs=n, road_seed=0)
    cart = CartPoleVectorEnv(num_envs=n)
    run_vector(fixed, a_vec, 50)
    run_vector(cart, a_cp, 50)
    samples: dict[str, list[float]] = {k: [] for k in ("cart", "clean", "fixed", "fresh", "fresh_clean")}
    for _ in range(max(1, args.rounds // 2)):
        samples["cart"].append(run_vector(cart, a_cp, 2000)[0])
        full, clean = run_vector(fixed, a_vec, n_vec)
        samples["fixed"].append(full)
        samples["clean"].append(clean)
        full, clean = run_vector(fresh, a_vec, n_vec)
        samples["fresh"].append(full)
        samples["fresh_clean"].append(clean)
    med = {k: statistics.median(v) for k, v in samples.items()}
    cp = med["cart"]
    print(f"(b) vector env, {n} envs, env-steps/s (median of {max(1, args.rounds // 2)} rounds)")
    print(f"    CartPoleVectorEnv                                  {cp:14,.0f}")
    print(f"    HalfCarRoad, fixed road, steps without a reset     {med['clean']:14,.0f}   ratio {med['clean'] / cp:.2f}  (target >= 0.5)")
    print(f"    HalfCarRoad, fixed road, whole episodes            {med['fixed']:14,.0f}   ratio {med['fixed'] / cp:.2f}")
    print(f"    HalfCarRoad, fresh roads, steps without a reset    {med['fresh_clean']:14,.0f}   ratio {med['fresh_clean'] / cp:.2f}")
    print(f"    HalfCarRoad, fresh roads, whole episodes           {med['fresh']:14,.0f}   ratio {med['fresh'] / cp:.2f}"
          "   (road synthesis ~1 ms per sub-env and episode)")
    ser, par = (1e6 * c for c in fixed._batch._cost)
    print(f"    kernel wall time per step: serial {ser:.0f} us, parallel {par:.0f} us (medians of recent calls; "
          f"the cheaper runs)")


if __name__ == "__main__":
    main()
