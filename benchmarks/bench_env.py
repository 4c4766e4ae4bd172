"""Side-by-side throughput of HalfCarRoad-v0 against Gymnasium's reference envs.

    .venv/bin/python benchmarks/bench_env.py [--rounds 5] [--vector-rounds 5] [--num-envs 1024]

(a) single env: ``gym.make("HalfCarRoad-v0")`` vs ``gym.make("Pendulum-v1")`` steps/s,
    both including their resets at episode ends (HalfCarRoad: a new 300 m road,
    synthesised, every 1229 steps; Pendulum: every 200 steps). Target ratio >= 1.3.
(b) native vector env at N envs vs ``CartPoleVectorEnv`` at N envs, env-steps/s,
    both autoresetting. Reported three ways: steps between episode ends (the
    kernel path), whole episodes on a fixed road (``road_seed=0``: resets without
    synthesis) and whole episodes with a fresh road per sub-env and episode (the
    default: synthesised at the reset, batched; and with the opt-in
    ``road_prefetch=True``, synthesised on a background thread while the lanes drive,
    kernels/prefetch.py); and with the opt-in ``road_bank=1000``, episodes cut from a
    bank of pre-synthesised roads (kernels/bank.py; built once, outside the timing).
    Targets: stepping >= 0.6, whole fresh-road episodes >= 0.5.

(c) fresh-road synthesis per road: the batched path the vector env resets with
    (kernels/roads.py, all roads of a step synthesised together and sampled straight
    into the lane tables; on one thread, and on numba's thread count as the vector env
    runs it for 32 roads or more) against the per-road path (Road.iso8608 +
    sample_table + the copy into a lane), side by side at 1, 16, 64 and 1024 roads; and the single env's
    reset time. Memory of the per-lane road tables at N envs.
(d) stable-baselines3 PPO, end-to-end training steps/s on HalfCarRoad-v0 through
    ``make_vec_env`` (SB3's DummyVecEnv of single envs) and through
    ``halfcar_env.sb3.make_sb3_vec_env`` (the native vector env), each against
    CartPole-v1 through ``make_vec_env`` with the same PPO settings (``--sb3``).

Both sides of a ratio run in this process, interleaved round by round (the machine
may be shared); each figure is the median over rounds (in (b), of the ratio between a
HalfCarRoad run and the CartPole run just before it). Actions are pre-drawn.
"""

from __future__ import annotations

import argparse
import functools
import statistics
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numba as nb
import numpy as np
from gymnasium.envs.classic_control.cartpole import CartPoleVectorEnv

import halfcar_env as hc
from halfcar_env.envs.config import EnvConfig
from halfcar_env.envs.vector import HalfCarRoadVectorEnv
from halfcar_env.kernels.layout import LANES
from halfcar_env.kernels.roads import sample_iso_roads

BANK = 1000  # road_bank of the bank lines: 100 km of each class of the paper road, 197 MB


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
    batch = getattr(env, "_batch", None)
    if batch is not None:  # road_prefetch: its next episode's roads, untimed, must not slow the env measured next
        batch.prefetch.wait()
    return n * n_steps / total, (n * clean_steps / clean if clean_steps else float("nan"))


def synthesis(rounds: int) -> None:
    """(c): microseconds per fresh road, batched vs per road, at several batch sizes."""
    cfg = EnvConfig()
    wb = cfg.params.wheelbase
    n = cfg.road_samples()
    print("(c) fresh roads (paper road, 12 296 samples), microseconds per road (median of rounds)")
    for m in (1, 16, 64, 1024):
        own = np.zeros((-(-m // LANES), n, 4, LANES), dtype=np.float32)
        seeds = list(range(m))

        def batched(m: int = m, seeds: list[int] = seeds, own: np.ndarray = own, threads: int = 1) -> float:
            t = time.perf_counter()
            sample_iso_roads(seeds, cfg.road_classes, cfg.segment_length, cfg.speed, cfg.dt, wb, own, np.arange(m),
                             threads=threads)  # fmt: skip
            return (time.perf_counter() - t) / m * 1e6

        def per_road(m: int = m, seeds: list[int] = seeds, own: np.ndarray = own) -> float:
            t = time.perf_counter()
            for i in seeds[: min(m, 64)]:
                table = hc.Road.iso8608(cfg.road_classes, cfg.segment_length, seed=i).sample_table(
                    cfg.speed, cfg.dt, wb, dtype=np.float32)
                own[i // LANES, :n, :, i % LANES] = table
            return (time.perf_counter() - t) / min(m, 64) * 1e6

        batched()
        res = interleave(rounds, {"batched": batched, "per_road": per_road,
                                  "threads": functools.partial(batched, threads=nb.get_num_threads())})  # fmt: skip
        print(f"    {m:5d} roads: batched {res['batched']:7.0f} us, per road {res['per_road']:7.0f} us, "
              f"speed-up {res['per_road'] / res['batched']:.2f}x; batched on {nb.get_num_threads()} threads "
              f"(the vector env's resets of >= 32 roads) {res['threads']:7.0f} us")
    print(f"    road tables: {n * 4 * 4 / 1e3:.0f} kB per env, {1024 * n * 16 / 1e6:.0f} MB at 1024 envs (float32)")


def sb3(timesteps: int, rounds: int) -> None:
    """(d): PPO training steps/s, HalfCarRoad-v0 vs CartPole-v1, same PPO settings."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from halfcar_env.sb3 import make_sb3_vec_env

    torch.set_num_threads(1)
    kw: dict[str, Any] = {"n_steps": 256, "batch_size": 256, "n_epochs": 4, "device": "cpu", "seed": 0, "verbose": 0}

    def run(make: Callable[[], Any]) -> Callable[[], float]:
        def go() -> float:
            model = PPO("MlpPolicy", make(), **kw)
            t = time.perf_counter()
            model.learn(timesteps)
            return timesteps / (time.perf_counter() - t)
        return go

    res = interleave(rounds, {
        "cartpole": run(lambda: make_vec_env("CartPole-v1", n_envs=8, seed=0)),
        "halfcar_dummy": run(lambda: make_vec_env("HalfCarRoad-v0", n_envs=8, seed=0)),
        "halfcar_native": run(lambda: make_sb3_vec_env(8)),
    })  # fmt: skip
    print(f"(d) SB3 PPO, 8 envs, n_steps 256, {timesteps} steps (median of {rounds} rounds), training steps/s")
    print(f"    CartPole-v1 (make_vec_env)                 {res['cartpole']:10,.0f}")
    print(f"    HalfCarRoad-v0 (make_vec_env)              {res['halfcar_dummy']:10,.0f}   ratio {res['halfcar_dummy'] / res['cartpole']:.2f}")
    print(f"    HalfCarRoad-v0 (make_sb3_vec_env, native)  {res['halfcar_native']:10,.0f}   ratio {res['halfcar_native'] / res['cartpole']:.2f}")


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
    ap.add_argument("--vector-rounds", type=int, default=5, help="rounds of (b), each HalfCarRoad run paired "
                    "with a CartPole run")
    ap.add_argument("--sb3", action="store_true", help="also (d): SB3 PPO end-to-end (needs the rl extra)")
    ap.add_argument("--sb3-steps", type=int, default=20_000)
    args = ap.parse_args()
    for name in ("rounds", "vector_rounds", "num_envs"):
        if getattr(args, name) < 1:
            ap.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    rng = np.random.default_rng(0)

    # ---- (a) single env
    hc_env = gym.make("HalfCarRoad-v0")
    hc_bank = gym.make("HalfCarRoad-v0", road_bank=BANK)
    resets: dict[gym.Env, list[float]] = {hc_env: [], hc_bank: []}
    for env, times in resets.items():
        env.reset(seed=0)
        for _ in range(30):
            t = time.perf_counter()
            env.reset()
            times.append(time.perf_counter() - t)
    pend = gym.make("Pendulum-v1")
    n_single = 3 * 1229  # three HalfCarRoad episodes, 18 Pendulum episodes
    a_hc = rng.uniform(-1, 1, (n_single, 2)).astype(np.float32)
    a_pd = rng.uniform(-2, 2, (n_single, 1)).astype(np.float32)
    run_single(hc_env, a_hc[:2000])  # compile / warm up
    run_single(pend, a_pd[:2000])
    reset_ms, bank_reset_ms = (statistics.median(times) * 1e3 for times in resets.values())
    res = interleave(args.rounds, {
        "halfcar": lambda: run_single(hc_env, a_hc)[0],
        "pendulum": lambda: run_single(pend, a_pd)[0],
        "bank": lambda: run_single(hc_bank, a_hc)[0],
    })  # fmt: skip
    print(f"(a) single env, {n_single} steps incl. resets, median of {args.rounds} rounds")
    print(f"    HalfCarRoad-v0 {res['halfcar']:10,.0f} steps/s   ({1e6 / res['halfcar']:.2f} us/step, reset {reset_ms:.2f} ms)")
    print(f"    Pendulum-v1    {res['pendulum']:10,.0f} steps/s   ({1e6 / res['pendulum']:.2f} us/step)")
    print(f"    ratio HalfCarRoad / Pendulum = {res['halfcar'] / res['pendulum']:.2f}   (target >= 1.3)")
    print(f"    ... road_bank={BANK}: {res['bank']:10,.0f} steps/s, ratio {res['bank'] / res['pendulum']:.2f} "
          f"(reset {bank_reset_ms:.2f} ms)")

    # ---- (b) vector env
    n = args.num_envs
    n_vec = 1229 * 2 + 20  # two HalfCarRoad episodes: each sub-env autoresets twice
    a_vec = rng.uniform(-1, 1, (64, n, 2)).astype(np.float32)
    a_cp = rng.integers(0, 2, (64, n)).astype(np.int64)
    fresh = HalfCarRoadVectorEnv(num_envs=n)
    fresh_pf = HalfCarRoadVectorEnv(num_envs=n, road_prefetch=True)
    fixed = HalfCarRoadVectorEnv(num_envs=n, road_seed=0)
    banked = HalfCarRoadVectorEnv(num_envs=n, road_bank=BANK)
    cart = CartPoleVectorEnv(num_envs=n)
    run_vector(fixed, a_vec, 50)
    run_vector(cart, a_cp, 50)
    run_vector(banked, a_vec, 50)  # builds the bank (once per process)
    # Each HalfCarRoad run has its own CartPole run just before it, and a figure is the median
    # over rounds of the ratio within a pair: the host's speed drifts over seconds, and a
    # CartPole run from another moment than its HalfCarRoad run measures the drift as well.
    envs = {"fixed": fixed, "fresh": fresh, "fresh_pf": fresh_pf, "bank": banked}
    ratios: dict[str, list[float]] = {k: [] for name in envs for k in (name, name + "_clean")}
    rates: dict[str, list[float]] = {k: [] for k in ratios}
    cart_rates: list[float] = []
    for _ in range(args.vector_rounds):
        for name, venv in envs.items():
            cp = run_vector(cart, a_cp, 2000)[0]
            full, clean = run_vector(venv, a_vec, n_vec)
            cart_rates.append(cp)
            for key, rate in ((name, full), (name + "_clean", clean)):
                rates[key].append(rate)
                ratios[key].append(rate / cp)
    cp = statistics.median(cart_rates)

    def line(label: str, key: str, note: str = "") -> None:
        r = ratios[key]
        print(f"    {label:50s} {statistics.median(rates[key]):12,.0f}   ratio {statistics.median(r):.2f} "
              f"[{min(r):.2f}-{max(r):.2f}]{note}")

    print(f"(b) vector env, {n} envs, env-steps/s: median over {args.vector_rounds} rounds of the ratio to the "
          f"CartPole run just before [range]")
    print(f"    {'CartPoleVectorEnv':50s} {cp:12,.0f}")
    line("HalfCarRoad, fixed road, steps without a reset", "fixed_clean", "  (target >= 0.6)")
    line("HalfCarRoad, fixed road, whole episodes", "fixed")
    line("HalfCarRoad, fresh roads, steps without a reset", "fresh_clean", "  (target >= 0.6)")
    line("HalfCarRoad, fresh roads, whole episodes", "fresh", "  (target >= 0.5; batched synthesis at the reset)")
    line("... road_prefetch=True, steps without a reset", "fresh_pf_clean",
         "  (the next roads are synthesised beside the stepping)")
    line("... road_prefetch=True, whole episodes", "fresh_pf")
    line(f"... road_bank={BANK}, steps without a reset", "bank_clean")
    line(f"... road_bank={BANK}, whole episodes", "bank", "  (episodes cut from a bank of pre-synthesised roads)")
    chooser = None if fixed._batch is None else fixed._batch._chooser
    assert chooser is not None, "the 1024-lane batch chooses its step kernel's build"
    ser, par = (1e6 * c for c in chooser.cost)
    print(f"    kernel wall time per step: serial {ser:.0f} us, parallel {par:.0f} us (medians of recent calls; "
          f"the cheaper runs)")
    synthesis(args.rounds)
    if args.sb3:
        sb3(args.sb3_steps, max(1, args.rounds // 2))


if __name__ == "__main__":
    main()
