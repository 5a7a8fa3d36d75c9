"""Atomic file writes: a temporary name in the target's folder, fsync, rename.

A reader of the target path sees either the previous file or the complete new
one, never a half-written file. The temporary is removed on every exit path
(an exception, ``KeyboardInterrupt`` included, while the content is written);
only a hard kill (SIGKILL, power loss) can leave one behind, and its name
(:data:`TEMP_PREFIX` ``<name>.<random>.tmp<suffix>``) lets
:class:`~udewalk.io.RunFolder` find and remove it on the next run.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from udewalk.io.strict_json import dumps_strict

#: Temporaries start with this, then the target's name (hidden on POSIX).
TEMP_PREFIX = ".udewalk-tmp."


def _umask_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


#: Mode of the files written (what ``open`` would give; ``mkstemp`` gives 0600).
_FILE_MODE = _umask_mode()


def is_temporary(path: Path) -> bool:
    """Whether ``path`` is named like a temporary of :func:`atomic_path`."""
    return path.name.startswith(TEMP_PREFIX)


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``.

    The temporary keeps ``path``'s extension (so writers that infer the format
    from it, like matplotlib's ``savefig``, work), is fsynced, then renamed over
    ``path`` and the folder fsynced. If the body raises, the temporary is
    removed and ``path`` is left as it was.

    Args:
        path: The file to write (its folder is created if missing).
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(
        prefix=f"{TEMP_PREFIX}{target.name}.", suffix=f".tmp{target.suffix}", dir=target.parent
    )
    tmp = Path(name)
    try:
        os.close(fd)
        os.chmod(tmp, _FILE_MODE)
        yield tmp
        _fsync_file(tmp)
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(target.parent)


def write_bytes_atomic(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return the path."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; return the path."""
    return write_bytes_atomic(path, text.encode("utf-8"))


def write_json_atomic(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as strict JSON (NaN and inf as null) to ``path`` atomically.

    See :func:`~udewalk.io.to_strict_json` for the conversions.
    """
    return write_text_atomic(path, dumps_strict(obj) + "\n")


def write_npz_atomic(path: str | Path, arrays: Mapping[str, Any]) -> Path:
    """``np.savez_compressed(path, **arrays)`` atomically; return the path.

    The file is named exactly ``path`` (no ``.npz`` is appended).
    """
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, **arrays)
    return Path(path)


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # not every platform opens folders
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
