"""The result store: one Parquet row per trial, keyed by the setup's hash, nothing lost.

Layout of a store folder::

    trials.parquet        compacted rows (written by :meth:`ResultStore.compact`)
    parts/<key>.parquet   one row per trial, written as each result arrives

Each part is written atomically (temporary name, fsync, rename), so a sweep
killed at any moment keeps every trial finished before it and no half file;
:meth:`ResultStore.compact` folds the parts into ``trials.parquet`` (atomically,
then removes them; a kill in between only leaves rows twice, and reading keeps
one per key). The columns are plain (bool, float64, string); reading a store
accepts only those types, so nothing read back is unpickled or executed.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from udewalk.errors import InvalidParameterError
from udewalk.io import atomic_path, is_temporary

_KEY = re.compile(r"^[0-9a-f]{64}$")
COMPACTED = "trials.parquet"
PARTS = "parts"


def _pyarrow() -> Any:
    import pyarrow
    import pyarrow.parquet

    return pyarrow


class ResultStore:
    """A folder of trial rows (module docstring).

    Args:
        path: The store's folder (created on the first write).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    @property
    def parts(self) -> Path:
        """Folder of the one-row files."""
        return self.path / PARTS

    @property
    def compacted(self) -> Path:
        """The compacted file."""
        return self.path / COMPACTED

    def keys(self) -> set[str]:
        """Keys of every stored trial (part file names and the compacted ``key`` column)."""
        found = set()
        if self.parts.is_dir():
            for entry in self.parts.iterdir():
                if entry.suffix == ".parquet" and _KEY.match(entry.stem):
                    found.add(entry.stem)
        if self.compacted.is_file():
            pq = _pyarrow().parquet
            table = pq.read_table(self.compacted, columns=["key"])
            found.update(str(k) for k in table.column("key").to_pylist())
        return found

    def write(self, row: Mapping[str, Any]) -> Path:
        """Write one trial's row (it carries its ``key``) as its own part, atomically."""
        key = row.get("key")
        if not isinstance(key, str) or not _KEY.match(key):
            raise InvalidParameterError("row.key", key, "must be a setup key (64 hex digits)")
        pa = _pyarrow()
        rows = [dict(row)]
        table = pa.Table.from_pylist(rows, schema=_schema(rows))
        path = self.parts / f"{key}.parquet"
        with atomic_path(path) as tmp:
            pa.parquet.write_table(table, tmp)
        return path

    def rows(self) -> list[dict[str, Any]]:
        """Every stored row, one per key (a part wins over the compacted row)."""
        by_key: dict[str, dict[str, Any]] = {}
        if self.compacted.is_file():
            for row in _read_rows(self.compacted):
                by_key[str(row["key"])] = row
        for path in self._part_files():
            for row in _read_rows(path):
                by_key[str(row["key"])] = row
        return [by_key[k] for k in sorted(by_key)]

    def compact(self) -> int:
        """Fold the parts into ``trials.parquet``; the number of rows it then holds."""
        parts = self._part_files()
        if not parts:
            return len(self.rows())
        rows = self.rows()
        pa = _pyarrow()
        table = pa.Table.from_pylist(rows, schema=_schema(rows))
        with atomic_path(self.compacted) as tmp:
            pa.parquet.write_table(table, tmp)
        for path in parts:
            path.unlink(missing_ok=True)
        return len(rows)

    def _part_files(self) -> list[Path]:
        if not self.parts.is_dir():
            return []
        return sorted(
            p
            for p in self.parts.iterdir()
            if p.suffix == ".parquet" and _KEY.match(p.stem) and not is_temporary(p)
        )


def _column_type(values: Iterable[Any]) -> Any:
    """bool, float64 or string for the values of a column (mixed: string)."""
    pa = _pyarrow()
    kinds = {type(v) for v in values if v is not None}
    if not kinds or kinds == {float}:
        return pa.float64()
    if kinds == {bool}:
        return pa.bool_()
    return pa.string()


def _schema(rows: list[dict[str, Any]]) -> Any:
    """The plain schema of ``rows``; values of a mixed (text) column become text in place."""
    pa = _pyarrow()
    names: dict[str, None] = {}
    for row in rows:
        names.update(dict.fromkeys(row))
    fields = []
    for name in names:
        values = [row.get(name) for row in rows]
        fields.append(pa.field(name, _column_type(values)))
    schema = pa.schema(fields)
    for row in rows:  # a mixed column holds text: turn the non-text values into it
        for f in schema:
            v = row.get(f.name)
            if f.type == pa.string() and v is not None and not isinstance(v, str):
                row[f.name] = str(v)
    return schema


def _read_rows(path: Path) -> list[dict[str, Any]]:
    """The rows of a store file; refuses any column that is not bool, float64 or string."""
    pa = _pyarrow()
    schema = pa.parquet.read_schema(path)  # checked before any data is read
    allowed = (pa.bool_(), pa.float64(), pa.string(), pa.large_string(), pa.null())
    for f in schema:
        if f.type not in allowed:
            raise InvalidParameterError(
                "store", str(path), f"column {f.name!r} has type {f.type}, not a plain column"
            )
    if "key" not in schema.names:
        raise InvalidParameterError("store", str(path), "has no 'key' column")
    rows: list[dict[str, Any]] = pa.parquet.read_table(path).to_pylist()
    return rows
