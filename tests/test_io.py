"""Atomic writes and CSV formatting (halfcar_env.util.io)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from halfcar_env.util.io import OutputDirectoryError, atomic_write, check_output_dir, format_value, read_csv, write_csv


def test_failed_write_leaves_target_and_no_temp_file(tmp_path: Path) -> None:
    target = tmp_path / "r.csv"
    target.write_text("old\n")
    with pytest.raises(RuntimeError):
        with atomic_write(target) as f:
            f.write("half of the new conte")
            raise RuntimeError("crash mid-write")
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["r.csv"]
    with pytest.raises(ValueError, match="row 1 has 1 cells"):
        write_csv(target, ["a", "b"], [[1, 2], [3]])
    assert target.read_text() == "old\n"


def test_csv_round_trips_floats_exactly(tmp_path: Path) -> None:
    values = np.random.default_rng(0).standard_normal((5, 3)) * 1e-3
    write_csv(tmp_path / "x.csv", ["a [m]", "b", "c"], values.tolist())
    header, back = read_csv(tmp_path / "x.csv")
    assert header == ["a [m]", "b", "c"]
    np.testing.assert_array_equal(back, values)
    assert (tmp_path / "x.csv").stat().st_mode & 0o777 == 0o644


def test_format_value() -> None:
    assert format_value(np.float64(0.1)) == format_value(0.1) == "0.1"
    assert format_value(np.int64(3)) == "3"
    assert format_value(float("nan")) == "nan" and format_value(None) == ""
    assert format_value('say "a,b"') == '"say ""a,b"""'


def test_check_output_dir(tmp_path: Path) -> None:
    assert check_output_dir(tmp_path / "new" / "deep").is_dir()
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(OutputDirectoryError, match="not a directory"):
        check_output_dir(f)
    with pytest.raises(OutputDirectoryError, match="cannot create"):
        check_output_dir(f / "sub")
