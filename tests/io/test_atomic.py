"""Atomic writes and strict JSON."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from udewalk.io import (
    atomic_path,
    dumps_strict,
    is_temporary,
    to_strict_json,
    write_bytes_atomic,
    write_json_atomic,
    write_npz_atomic,
)


def test_write_replaces_the_whole_file(tmp_path: Path) -> None:
    target = tmp_path / "sub" / "a.bin"
    write_bytes_atomic(target, b"first, long content")
    write_bytes_atomic(target, b"second")
    assert target.read_bytes() == b"second"
    assert sorted(p.name for p in target.parent.iterdir()) == ["a.bin"]


@pytest.mark.parametrize("error", [RuntimeError("boom"), KeyboardInterrupt()])
def test_temporary_removed_and_target_kept_when_the_write_fails(
    tmp_path: Path, error: BaseException
) -> None:
    target = tmp_path / "summary.json"
    target.write_text("old")
    seen: list[Path] = []
    with pytest.raises(type(error)), atomic_path(target) as tmp:
        seen.append(tmp)
        tmp.write_text("half")
        raise error
    assert target.read_text() == "old"
    assert is_temporary(seen[0]) and not seen[0].exists()
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def test_temporary_keeps_the_extension_for_writers_that_infer_the_format(
    tmp_path: Path,
) -> None:
    with atomic_path(tmp_path / "com.png") as tmp:
        assert tmp.suffix == ".png" and tmp.parent == tmp_path
        tmp.write_bytes(b"png")
    assert (tmp_path / "com.png").read_bytes() == b"png"


def test_npz_is_named_exactly_and_reads_back(tmp_path: Path) -> None:
    path = write_npz_atomic(tmp_path / "trajectory.npz", {"t": np.arange(3.0)})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trajectory.npz"]
    with np.load(path) as data:
        np.testing.assert_array_equal(data["t"], [0.0, 1.0, 2.0])


@dataclass(frozen=True)
class _Point:
    x: float
    tags: tuple[str, ...]


def test_strict_json_replaces_non_finite_numbers_and_converts_numpy() -> None:
    obj = {
        "nan": math.nan,
        "inf": -math.inf,
        "np_nan": np.float64("nan"),
        "np_int": np.int64(7),
        "np_bool": np.bool_(True),
        "array": np.array([[1.0, np.inf], [np.nan, 2.0]]),
        "point": _Point(np.float32(0.5), ("a",)),  # type: ignore[arg-type]
        "path": Path("out/x"),
        3: (1, 2),
    }
    converted = to_strict_json(obj)
    assert converted == {
        "nan": None,
        "inf": None,
        "np_nan": None,
        "np_int": 7,
        "np_bool": True,
        "array": [[1.0, None], [None, 2.0]],
        "point": {"x": 0.5, "tags": ["a"]},
        "path": "out/x",
        "3": [1, 2],
    }
    text = dumps_strict(obj)
    assert "NaN" not in text and "Infinity" not in text
    assert json.loads(text) == converted


def test_strict_json_refuses_unknown_objects() -> None:
    with pytest.raises(TypeError, match="object"):
        to_strict_json({"x": object()})


def test_json_file_is_strict(tmp_path: Path) -> None:
    path = write_json_atomic(tmp_path / "s.json", {"x": math.nan, "y": [np.inf, 1.5]})
    text = path.read_text()
    assert text.endswith("\n")
    json.loads(text, parse_constant=_refuse)


def _refuse(name: str) -> None:
    raise AssertionError(f"non-strict JSON constant {name}")
