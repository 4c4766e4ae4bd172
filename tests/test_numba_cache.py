"""A change to a kernel source or a layout constant recompiles every kernel that depends on it.

Numba's own cache checks only the file that defines a kernel; the control kernels
inline the Newmark update of another file. ``halfcar_env.util.numba_cache`` stamps
every kernel with all of ``kernels/`` and the road modules they inline. These tests prove it on copies of the package
with a warm cache, in fresh processes (``NUMBA_DEBUG_CACHE`` says what was loaded): one
cold compile, then the two edits' recompiles side by side (4.6 min for the pair, against
9.1 min when each test compiled its own copy twice in turn).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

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


def _probe_env(root: Path) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(root), "NUMBA_DEBUG_CACHE": "1"}


def _start_probe(root: Path) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-c", PROBE], cwd=root, env=_probe_env(root), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip


def _probe_result(proc: subprocess.Popen[str], root: Path) -> tuple[dict, str]:
    stdout, stderr = proc.communicate(timeout=900)
    assert proc.returncode == 0, stderr[-3000:]
    line = next(ln for ln in stdout.splitlines() if ln.startswith("RESULT "))
    out = json.loads(line[len("RESULT "):])
    assert Path(out["file"]).resolve().is_relative_to(root.resolve()), "the probe must import the copy"
    return out, stdout


def run_probe(root: Path) -> tuple[dict, str]:
    return _probe_result(_start_probe(root), root)


def loaded_from_cache(log: str, kernel: str) -> bool:
    return any("data loaded from" in ln and kernel in ln for ln in log.splitlines())


def edit(path: Path, old: str, new: str) -> None:
    src = path.read_text()
    assert old in src, f"{old!r} not in {path.name}"
    path.write_text(src.replace(old, new))


class CacheRuns(NamedTuple):
    """The probe's results and logs on the package copies, before and after the edits."""

    base: dict  # first run of the copy: compiles and caches
    again: dict  # second run: from the cache
    again_log: str
    copied: dict  # a copy of the warm copy (cache included), unedited: from the cache too
    copied_log: str
    newmark: dict  # the first copy after an edit of kernels/newmark.py
    newmark_log: str
    layout: dict  # the second copy after an edit of kernels/layout.py
    layout_log: str


@pytest.fixture(scope="module")
def cache_runs(tmp_path_factory: pytest.TempPathFactory) -> CacheRuns:
    """One cold compile, then the two edits' recompiles side by side (each ~2 min on one core)."""
    first = tmp_path_factory.mktemp("newmark")
    shutil.copytree(PACKAGE, first / "halfcar_env", ignore=shutil.ignore_patterns("__pycache__"))
    base, _ = run_probe(first)
    again, again_log = run_probe(first)
    # the warm copy copied with its cache (copytree keeps the files' mtimes, which numba's index checks)
    second = tmp_path_factory.mktemp("layout")
    shutil.copytree(first / "halfcar_env", second / "halfcar_env")
    copied, copied_log = run_probe(second)
    # a changed tire-force factor inside the shared Newmark update (kernels/newmark.py)
    edit(first / "halfcar_env" / "kernels" / "newmark.py",
         "R_f = m_tf * p_f - f_front + c_tf * q_f + F_tf", "R_f = m_tf * p_f - f_front + c_tf * q_f + 1.25 * F_tf")
    # fewer lanes per block and spare rows in the control block: every offset moves
    layout = second / "halfcar_env" / "kernels" / "layout.py"
    edit(layout, "LANES: Final[int] = 16", "LANES: Final[int] = 8")
    edit(layout, "CONTROL_ROWS: Final[int] = ROW_PHYS + N_PHYS", "CONTROL_ROWS: Final[int] = ROW_PHYS + N_PHYS + 3")
    procs = [_start_probe(first), _start_probe(second)]
    try:
        (newmark, newmark_log), (moved, layout_log) = (_probe_result(p, r) for p, r in zip(procs, (first, second)))
    finally:
        for p in procs:
            if p.returncode is None:  # a failure left it running
                p.kill()
                p.communicate()
    return CacheRuns(base, again, again_log, copied, copied_log, newmark, newmark_log, moved, layout_log)


@pytest.mark.slow
def test_newmark_change_reaches_population_and_control_kernels(cache_runs: CacheRuns) -> None:
    r = cache_runs
    assert r.again == r.base
    assert loaded_from_cache(r.again_log, "interval_serial")
    assert loaded_from_cache(r.again_log, "_population_rms_kernel")
    assert not loaded_from_cache(r.newmark_log, "interval_serial"), "the control kernel ran stale compiled code"
    assert not np.allclose(r.newmark["f"], r.base["f"], rtol=1e-6), "evaluate_designs did not see the change"
    assert not np.allclose(r.newmark["rewards"], r.base["rewards"], rtol=1e-6), "the env step did not see the change"


@pytest.mark.slow
def test_layout_change_recompiles_and_runs(cache_runs: CacheRuns) -> None:
    r = cache_runs
    # the copy's cache was fresh before the edit, so a kernel not loaded after it was recompiled because of it
    assert (r.copied["f"], r.copied["rewards"]) == (r.base["f"], r.base["rewards"])  # "file" differs
    assert loaded_from_cache(r.copied_log, "interval_serial")
    assert loaded_from_cache(r.copied_log, "_population_rms_kernel")
    assert not loaded_from_cache(r.layout_log, "interval_serial")
    assert not loaded_from_cache(r.layout_log, "_population_rms_kernel")
    np.testing.assert_allclose(r.layout["f"], r.base["f"], rtol=1e-9)
    np.testing.assert_allclose(r.layout["rewards"], r.base["rewards"], rtol=1e-9)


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


def _compiled_helpers(fn: object) -> set[object]:
    """The njit-compiled functions that ``fn``'s code names as globals, transitively (what a
    kernel may inline from other modules)."""
    from numba.core.registry import CPUDispatcher

    seen: set[object] = set()
    todo = [fn]
    while todo:
        py = todo.pop().py_func  # type: ignore[attr-defined]
        codes, names = [py.__code__], set()
        while codes:  # the function's code and any nested code objects
            code = codes.pop()
            names.update(code.co_names)
            codes.extend(c for c in code.co_consts if hasattr(c, "co_names"))
        for name in names:
            helper = py.__globals__.get(name)
            if isinstance(helper, CPUDispatcher) and helper not in seen:
                seen.add(helper)
                todo.append(helper)
    return seen


def test_cache_stamp_covers_every_module_a_cached_kernel_inlines() -> None:
    """Every compiled helper a cached kernel reaches is defined in its own file or in one of
    the files that stamp the cache: a helper from an unlisted module (the Hermite pieces
    kernels/roads.py inlines, before their module was listed) would keep old compiled code after an edit."""
    import importlib
    import inspect
    import pkgutil

    from numba.core.registry import CPUDispatcher

    import halfcar_env
    from halfcar_env.util.numba_cache import _dependency_files, cache_available

    if not cache_available():
        pytest.skip("this numba compiles without the on-disk cache: there is no stamp to check")
    stamped = {f.resolve() for f in _dependency_files()}
    kernels = []
    for info in pkgutil.walk_packages(halfcar_env.__path__, "halfcar_env."):
        module = importlib.import_module(info.name)
        kernels += [v for v in vars(module).values() if isinstance(v, CPUDispatcher)
                    and v.py_func.__module__ == module.__name__ and type(v._cache).__name__ != "NullCache"]  # fmt: skip
    assert len(kernels) >= 20, "the package's cached kernels were not found"
    unstamped, reached = set(), set()
    for kernel in kernels:
        own = Path(inspect.getfile(kernel.py_func)).resolve()
        for helper in _compiled_helpers(kernel):
            src = Path(inspect.getfile(helper.py_func)).resolve()
            reached.add(src)
            if src != own and src not in stamped:
                unstamped.add(f"{kernel.py_func.__qualname__} -> {helper.py_func.__module__}.{helper.py_func.__qualname__}")
    assert not unstamped, f"cached kernels inline helpers from files outside the cache stamp: {sorted(unstamped)}"
    assert PACKAGE / "road" / "hermite.py" in reached, "kernels/roads.py inlines road/hermite.py's Hermite pieces"
