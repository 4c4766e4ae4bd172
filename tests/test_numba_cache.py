"""A change to a kernel source or a layout constant recompiles every kernel that depends on it.

Numba's own cache checks only the file that defines a kernel; the control kernels
inline the Newmark update of another file. ``halfcar_env.util.numba_cache`` stamps
every kernel with all of ``kernels/``. These tests prove it on a copy of the package
with a warm cache, in fresh processes (``NUMBA_DEBUG_CACHE`` says what was loaded).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "halfcar_env"

PROBE = """
import json
import gymnasium as gym
import numpy as np
import halfcar_env as hc
road = hc.Road.iso8608("C", 40.0, seed=1)
f = hc.evaluate_designs(np.array(hc.PAPER_DESIGNS["A"]), road)[0]
env = gym.make("HalfCarRoad-v0", road_classes="C", segment_length=40.0, road_seed=1)
env.reset(seed=0)
rewards = [env.step(np.array([0.3, -0.2]))[1] for _ in range(20)]
print("RESULT " + json.dumps({"f": f.tolist(), "rewards": rewards, "file": hc.__file__}))
"""


def run_probe(root: Path) -> tuple[dict, str]:
    env = {**os.environ, "PYTHONPATH": str(root), "NUMBA_DEBUG_CACHE": "1"}
    res = subprocess.run([sys.executable, "-c", PROBE], cwd=root, env=env, capture_output=True, text=True,
                         timeout=600)  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    line = next(ln for ln in res.stdout.splitlines() if ln.startswith("RESULT "))
    out = json.loads(line[len("RESULT "):])
    assert Path(out["file"]).resolve().is_relative_to(root.resolve()), "the probe must import the copy"
    return out, res.stdout


def loaded_from_cache(log: str, kernel: str) -> bool:
    return any("data loaded from" in ln and kernel in ln for ln in log.splitlines())


def edit(path: Path, old: str, new: str) -> None:
    src = path.read_text()
    assert old in src, f"{old!r} not in {path.name}"
    path.write_text(src.replace(old, new))


@pytest.fixture()
def package_copy(tmp_path: Path) -> Path:
    shutil.copytree(PACKAGE, tmp_path / "halfcar_env", ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path


@pytest.mark.slow
def test_newmark_change_reaches_population_and_control_kernels(package_copy: Path) -> None:
    base, _ = run_probe(package_copy)  # compiles and caches
    again, log = run_probe(package_copy)
    assert again == base
    assert loaded_from_cache(log, "interval_serial") and loaded_from_cache(log, "_population_rms_kernel")
    # a changed tire-force factor inside the shared Newmark update (kernels/newmark.py)
    edit(package_copy / "halfcar_env" / "kernels" / "newmark.py",
         "R_f = m_tf * p_f - f_front + c_tf * q_f + F_tf", "R_f = m_tf * p_f - f_front + c_tf * q_f + 1.25 * F_tf")
    changed, log = run_probe(package_copy)
    assert not loaded_from_cache(log, "interval_serial"), "the control kernel ran stale compiled code"
    assert not np.allclose(changed["f"], base["f"], rtol=1e-6), "evaluate_designs did not see the change"
    assert not np.allclose(changed["rewards"], base["rewards"], rtol=1e-6), "the env step did not see the change"


@pytest.mark.slow
def test_layout_change_recompiles_and_runs(package_copy: Path) -> None:
    base, _ = run_probe(package_copy)
    # fewer lanes per block and spare rows in the control block: every offset moves
    layout = package_copy / "halfcar_env" / "kernels" / "layout.py"
    edit(layout, "LANES: Final[int] = 16", "LANES: Final[int] = 8")
    edit(layout, "CONTROL_ROWS: Final[int] = ROW_PHYS + N_PHYS", "CONTROL_ROWS: Final[int] = ROW_PHYS + N_PHYS + 3")
    moved, log = run_probe(package_copy)
    assert not loaded_from_cache(log, "interval_serial") and not loaded_from_cache(log, "_population_rms_kernel")
    np.testing.assert_allclose(moved["f"], base["f"], rtol=1e-9)
    np.testing.assert_allclose(moved["rewards"], base["rewards"], rtol=1e-9)


def _add(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    for i in range(out.size):
        out[i] = a[i] + b[i]


def _define_line(dispatcher: object) -> str:
    ir = "".join(dispatcher.inspect_llvm().values())  # type: ignore[attr-defined]
    return next(line for line in ir.splitlines() if line.startswith("define") and "_add" in line)


def test_noalias_promise_reaches_llvm() -> None:
    """``cached_njit(noalias=True)`` compiles through the noalias pipeline, which marks the
    arrays' data pointers ``noalias`` for LLVM (so the synthesis kernels' 16-lane loops
    vectorise without a run-time overlap test) and gives the plain build's values."""
    import numba as nb

    from halfcar_env.util.numba_cache import _NoAliasCompiler, cached_njit

    assert cached_njit(noalias=True)(_add)._compiler.pipeline_class is _NoAliasCompiler
    assert cached_njit()(_add)._compiler.pipeline_class is not _NoAliasCompiler
    plain, promised = nb.njit(_add), nb.njit(pipeline_class=_NoAliasCompiler)(_add)  # uncached: inspectable
    x = np.linspace(-1.0, 2.0, 37)
    out_plain, out_promised = np.empty_like(x), np.empty_like(x)
    plain(x, x[::-1].copy(), out_plain)
    promised(x, x[::-1].copy(), out_promised)
    assert np.array_equal(out_plain, out_promised)
    # three arrays: each one's meminfo, parent and data pointers gain the attribute
    assert _define_line(promised).count("noalias") >= _define_line(plain).count("noalias") + 3
