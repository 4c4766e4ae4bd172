"""Fixtures shared by the leaderboard tests (test_leaderboard.py, test_guarantees_runs.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

#: A one-scenario suite with two public seeds and one held-out seed: CLI tests stay fast.
TINY_SUITE = """\
suite: tiny
version: 3
defaults: {segment_length: 40.0, actuator: active, observation: sensors}
scenarios:
  - {name: C-20, road_classes: C, speed: 20.0}
seeds: {public: [0, 1], held_out: [7]}
"""


@pytest.fixture()
def tiny_suite(tmp_path: Path) -> Path:
    """:data:`TINY_SUITE` as a YAML file."""
    p = tmp_path / "tiny.yaml"
    p.write_text(TINY_SUITE)
    return p
