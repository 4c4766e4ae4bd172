"""README runs as written: every python block in a fresh interpreter in an empty directory,
and its kwarg table lists every option of the env."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from halfcar_env.envs.config import env_options

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
BLOCKS = re.findall(r"```python\n(.*?)```", README, flags=re.S)


def test_readme_has_python_blocks() -> None:
    assert len(BLOCKS) >= 4


@pytest.mark.slow
@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_readme_python_block_runs_as_is(index: int, tmp_path: Path) -> None:
    res = subprocess.run([sys.executable, "-c", BLOCKS[index]], cwd=tmp_path, capture_output=True, text=True,
                         timeout=600)  # fmt: skip
    assert res.returncode == 0, f"README python block {index}:\n{BLOCKS[index]}\n{res.stderr[-3000:]}"


def test_readme_kwarg_table_lists_every_option() -> None:
    table = README[README.index("| kwarg | default | meaning |"):]
    table = table[:table.index("\n\n")]
    for name in env_options():
        assert f"`{name}`" in table, name
