"""The committed reference leaderboard (results/standard/): complete, consistent, and reproducible."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from baselines.suites import load_suite

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results" / "standard"
LEARNED = ("ppo", "sac", "td3")


def _doc() -> dict:
    return json.loads((RESULTS / "leaderboard.json").read_text())


def test_committed_leaderboard_is_complete() -> None:
    doc = _doc()
    suite = load_suite("standard")
    assert (doc["suite"], doc["suite_version"], doc["suite_sha256"]) == ("standard", suite.version, suite.sha256)
    rows = {r["policy"]: r for r in csv.DictReader((RESULTS / "leaderboard.csv").open())}
    for algo in LEARNED:
        spec = f"{algo}:results/standard/models/{algo}-seed*"
        row = rows[spec]
        seeds = [int(s) for s in row["train_seeds"].split()]
        assert len(seeds) >= 3
        for s in seeds:
            model = RESULTS / "models" / f"{algo}-seed{s}"
            assert all((model / f).is_file() for f in ("model.zip", "vecnormalize.pkl", "config.json"))
            assert (model / "model.zip").stat().st_size < 1_500_000  # small enough to commit
        assert float(row["score_ci_high"]) < 1.0 and float(row["held_out_score_ci_high"]) < 1.0  # beats passive
    for name in ("skyhook", "groundhook", "hybrid", "lqr", "lqr-preview", "mpc"):
        assert float(rows[name]["score"]) <= 1.0 and float(rows[name]["held_out_score"]) <= 1.0
    # the MPC: at least as good as lqr-preview (within 2 %) with no more travel-limit hits
    mpc, prev = rows["mpc"], rows["lqr-preview"]
    assert float(mpc["score"]) <= 1.02 * float(prev["score"])
    assert float(mpc["travel_limit_hits"]) <= float(prev["travel_limit_hits"])
    timing = next(r for r in doc["splits"]["public"] if r["policy"] == "mpc")["timing_ms"]
    assert timing["solve_ms_mean"] > 0.0


@pytest.mark.slow
def test_committed_model_rescores_to_its_committed_figures(tmp_path: Path) -> None:
    """`--policies ppo:results/standard/models/ppo-seed0` reproduces the seed-0 episodes of the group.

    Bit for bit on the CPU that made them; across CPUs to ~1e-7 relative (measured: an
    AMD EPYC with AVX-512 against the Xeon with AVX2 the results were made on), because
    NumPy's SIMD sin/cos/exp (the road synthesis) and torch's kernels differ in the last
    bits between instruction sets, and the closed loop carries that along.
    """
    from baselines.evaluate import run_episode
    from baselines.policies import make_policy

    doc = _doc()
    group = "ppo:results/standard/models/ppo-seed*"
    committed = {(e["scenario"], e["seed"], e["split"]): e["metrics"] for e in doc["episodes"]
                 if e["policy"] == group and e.get("train_seed") == 0 and e["metrics"]}  # fmt: skip
    policy = make_policy(f"ppo:{RESULTS / 'models' / 'ppo-seed0'}")
    suite = load_suite("standard")
    episodes = [e for e in suite.episodes() if (e.scenario.name, e.seed, e.split) in committed]
    chosen = [e for e in episodes if e.scenario.name == "ABC-24-active"][:2] + [episodes[-1]]  # public and held-out
    for ep in chosen:
        assert run_episode(policy, ep).metrics == pytest.approx(committed[(ep.scenario.name, ep.seed, ep.split)],
                                                                 rel=1e-6), ep.key  # fmt: skip


def test_committed_pareto_result_is_consistent() -> None:
    """results/pareto-quick: the README headline's numbers, and every learned point's model is committed."""
    doc = json.loads((ROOT / "results" / "pareto-quick" / "pareto.json").read_text())
    assert doc["hv_active"] > doc["hv_passive"] > 0.0
    assert doc["hv_gain"] == pytest.approx(doc["hv_active"] / doc["hv_passive"] - 1.0, rel=1e-12)
    assert doc["passive_check_max_rel_diff"] < 1e-9  # the passive centre through the control path
    learned = [p["policy"] for p in doc["points"] if p["policy"].split(":")[0] in LEARNED]
    assert any("ppo-comfort" in p for p in learned) and any("ppo-grip" in p for p in learned)
    for spec in learned:
        model = ROOT / spec.split(":", 1)[1]
        assert all((model / f).is_file() for f in ("model.zip", "vecnormalize.pkl", "config.json")), spec
