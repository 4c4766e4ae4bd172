"""The physics core imports no gymnasium; imports only point down the layer picture."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "halfcar_env"
PHYSICS = ["params", "iso8608", "road", "model", "newmark", "simulate", "spectral", "metrics", "control", "lanes", "io", "distributed"]


def imported_modules(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            names.add(("." * node.level) + (node.module or ""))
    return names


@pytest.mark.parametrize("module", PHYSICS)
def test_physics_module_imports_no_gym_api(module: str) -> None:
    names = imported_modules(PACKAGE / f"{module}.py")
    gym = {n for n in names if n.split(".")[0] in {"gymnasium", "gym", "stable_baselines3"}}
    upward = {n for n in names if n.lstrip(".") in {"env", "vector_env", "sb3", "registration", "render"}}
    assert not gym and not upward, (module, gym | upward)
