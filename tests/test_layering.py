"""Imports only point down the layer picture (ARCHITECTURE.md), package by package.

    util  <-  params  <-  road, model  <-  kernels  <-  simulate, spectral, metrics  <-  envs
                          model <- quadrature <- spectral <- lyapunov (the oracles)
                                                                                     <-  nsga2_study, baselines

``kernels/`` and ``road/`` import nothing from ``envs/``; nothing below ``envs/``
imports gymnasium or stable-baselines3; the physics modules never import the
packages above them.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "halfcar_env"
GYM_API = {"gymnasium", "gym", "stable_baselines3"}
#: Each layer of halfcar_env and the halfcar_env modules/subpackages it must not import.
LAYERS: dict[str, set[str]] = {
    "util": {"params", "road", "model", "kernels", "simulate", "spectral", "metrics", "envs", "sb3"},
    "params.py": {"road", "model", "kernels", "simulate", "spectral", "metrics", "envs", "sb3"},
    "road": {"model", "kernels", "simulate", "spectral", "metrics", "envs", "sb3"},
    "model.py": {"road", "kernels", "simulate", "spectral", "metrics", "envs", "sb3"},
    "kernels": {"simulate", "spectral", "metrics", "envs", "sb3"},
    "simulate.py": {"spectral", "envs", "sb3"},
    "spectral.py": {"simulate", "envs", "sb3"},
    "metrics.py": {"simulate", "spectral", "kernels", "envs", "sb3"},
    "quadrature.py": {"road", "kernels", "simulate", "spectral", "metrics", "lyapunov", "envs", "sb3"},
    "lyapunov.py": {"kernels", "simulate", "metrics", "envs", "sb3"},  # an oracle beside spectral
}
BELOW_ENVS = list(LAYERS)


def modules_of(layer: str) -> list[Path]:
    path = PACKAGE / layer
    return sorted(path.glob("*.py")) if path.is_dir() else [path]


def halfcar_imports(path: Path) -> tuple[set[str], set[str]]:
    """(top-level names of external imports, halfcar_env submodules imported) of a file."""
    rel = path.relative_to(ROOT).with_suffix("").parts  # e.g. ("halfcar_env", "kernels", "interval")
    external: set[str] = set()
    internal: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                (internal.add(parts[1]) if parts[0] == "halfcar_env" and len(parts) > 1 else external.add(parts[0]))
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                parts = (node.module or "").split(".")
                if parts[0] == "halfcar_env":
                    internal.update([parts[1]] if len(parts) > 1 else [a.name for a in node.names])
                else:
                    external.add(parts[0])
            else:
                base = list(rel[:-node.level])  # the package the dots lead to
                target = base + (node.module.split(".") if node.module else [])
                if len(target) > 1:
                    internal.add(target[1])
                else:  # "from .. import x" at the top package
                    internal.update(a.name for a in node.names)
    return external, internal


@pytest.mark.parametrize("layer", BELOW_ENVS)
def test_layer_imports_point_down(layer: str) -> None:
    for path in modules_of(layer):
        external, internal = halfcar_imports(path)
        assert not (external & GYM_API), (path.name, external & GYM_API)
        upward = internal & LAYERS[layer]
        assert not upward, f"{path.relative_to(ROOT)} imports {sorted(upward)} from a layer above it"


def test_every_module_is_in_a_layer() -> None:
    """A new module must be placed in the picture (and so checked) before it lands."""
    known = {p.name for layer in BELOW_ENVS for p in modules_of(layer)} | {"__init__.py"}
    top = {p.name for p in PACKAGE.glob("*.py")}
    assert top - known <= {"sb3.py"}, top - known
    for path in (PACKAGE / "envs").glob("*.py"):  # the env layer may import everything below
        _, internal = halfcar_imports(path)
        assert "sb3" not in internal or path.name in ("sb3.py", "__init__.py")


def test_study_and_baselines_use_the_public_layers() -> None:
    """The study and the baselines never reach into private kernel modules."""
    for pkg in ("nsga2_study", "baselines"):
        for path in (ROOT / pkg).glob("*.py"):
            src = path.read_text()
            assert "halfcar_env.kernels.interval" not in src and "halfcar_env.kernels.newmark" not in src, path


def test_the_checker_sees_relative_imports() -> None:
    """The AST walk resolves ``from ..envs import x`` and ``from .layout import y``."""
    ext, internal = halfcar_imports(PACKAGE / "kernels" / "backend.py")
    assert {"kernels", "road", "model", "params"} <= internal
    assert "numpy" in ext
