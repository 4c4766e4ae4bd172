"""Tuning: the candidates, the committed tuned gains and their record, and a tiny search end to end."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from baselines import tune
from baselines.controllers import TUNED_DIR
from baselines.suites import load_suite


def test_candidates_are_reproducible_and_inside_the_space() -> None:
    a, b = tune.candidates("hybrid", "semi_active"), tune.candidates("hybrid", "semi_active")
    assert a == b
    space = tune.SPACES["hybrid"]["semi_active"]
    assert len(a) == space.n + 2
    assert a[0] == {k: v for k, v in tune.UNTUNED["hybrid"].items()}  # the untuned gains come first
    assert a[1] == {"c_sky": 0.0, "c_gnd": 0.0, "base_damping": 1.0, "alpha": 0.5}  # then the law off
    for g in a[2:]:
        assert g["alpha"] == 0.5
        for k, p in space.params.items():
            assert p.low <= g[k] <= p.high * 1.005 and float(f"{g[k]:.3g}") == g[k]
    # log-uniform gains spread over decades; the Sobol points fill the unit square
    c = np.log10([g["c_sky"] for g in a[2:]])
    assert c.min() < 3.6 and c.max() > 4.4
    assert len(tune.candidates("lqr", "active")) == tune.SPACES["lqr"]["active"].n + 1  # no "off" for LQR


@pytest.mark.parametrize("controller", sorted(tune.SPACES))
def test_committed_gains_and_their_record(controller: str) -> None:
    """Every mode is tuned on this suite version; the tuned gains are the best admissible candidate, and
    no tuned controller is worse than the passive car (1.0), on the public or the held-out seeds."""
    doc = yaml.safe_load((TUNED_DIR / f"{controller}.yaml").read_text())
    suite = load_suite(doc["tuned_on"]["suite"])
    assert doc["tuned_on"]["suite_sha256"] == suite.sha256, "the suite changed: rerun python -m baselines.tune"
    assert set(doc["modes"]) == set(tune.SPACES[controller])
    for mode, rec in doc["modes"].items():
        space = tune.SPACES[controller][mode]
        assert len(rec["search"]["candidates"]) == len(tune.candidates(controller, mode))
        pub, held = rec["public"]["tuned"], rec["held_out"]["tuned"]
        assert pub["score"] <= 1.0 + 1e-9 and held["score"] <= 1.0 + 1e-9, (mode, pub, held)
        hits = rec["search"]["limit_hits_cap"]
        assert hits == max(rec["search"]["passive_limit_hits"], rec["public"]["untuned"]["limit_hits"])
        assert pub["limit_hits"] <= hits and pub["chatter"] <= (space.chatter_limit or np.inf)
        # the best of the candidates within the chatter cap that hit the stops no more than passive or untuned
        tol = 1e-5  # the candidates' figures are recorded to 5 decimals
        cap = None if space.chatter_limit is None else space.chatter_limit + tol
        ok = [c for c in rec["search"]["candidates"] if tune.admissible_result(c, cap, hits + tol)]
        assert pub["score"] == pytest.approx(min(c["score"] for c in ok), abs=1e-5)
        if tune.admissible_result(rec["public"]["untuned"], space.chatter_limit, hits):
            assert pub["score"] <= rec["public"]["untuned"]["score"] + 1e-12


TINY = """\
suite: tiny
version: 1
defaults: {segment_length: 25.0, observation: sensors}
scenarios:
  - {name: C-20, road_classes: C, speed: 20.0, actuator: active}
seeds: {public: [0, 1], held_out: [9]}
"""


def test_tune_writes_a_file_the_controllers_can_read(tmp_path: Path, monkeypatch) -> None:
    suite_file = tmp_path / "tiny.yaml"
    suite_file.write_text(TINY)
    monkeypatch.setitem(tune.SPACES, "skyhook", {"active": tune.Space({"c_sky": tune.Param(5e3, 5e4)}, n=2)})
    out = tmp_path / "tuned"
    written = tune.tune(["skyhook"], load_suite(suite_file), out)
    doc = yaml.safe_load(written["skyhook"].read_text())
    rec = doc["modes"]["active"]
    cands = rec["search"]["candidates"]
    assert len(cands) == 4 and cands[1]["c_sky"] == 0.0
    best = min(cands, key=lambda c: c["score"])
    assert rec["gains"] == {"c_sky": best["c_sky"]}
    assert rec["public"]["tuned"]["score"] == pytest.approx(best["score"], abs=1e-5)
    assert rec["held_out"]["tuned"]["score"] < 1.0  # skyhook helps on the held-out road too
    assert written["skyhook"].read_text().startswith("# Tuned gains of the skyhook controller")
