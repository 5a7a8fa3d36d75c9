"""An experiment's output folder: checked first, summary written first and last, stops survived.

The contract a run gets from :class:`RunFolder`:

1. :meth:`RunFolder.check` refuses, before any work, a path that is an
   existing file, a path inside a file, and a folder that cannot be written
   (:class:`~udewalk.errors.InvalidParameterError` named ``out``).
2. :meth:`RunFolder.running` writes ``summary.json`` first, with
   ``"outcome": "running"``, and guarantees that it ends with a final outcome
   whatever ends the run: the run's own :meth:`RunFolder.finish`; an exception
   (``"error"``, with its type and message); SIGINT or SIGTERM
   (``"interrupted"``, with the signal). The first SIGINT/SIGTERM raises
   :class:`KeyboardInterrupt` in the run; any later one, and any one while a
   final write is under way (:meth:`RunFolder.finalizing`), is deferred until
   the summary is complete, then raised as :class:`KeyboardInterrupt` if nothing
   else is.
3. Every file goes through :mod:`udewalk.io.atomic` (temporary name in the
   folder, fsync, rename; the temporary removed on every exit path).

Stale files (``overwrite_policy``):

``"remove-stale"`` (the default)
    When the run starts, right after the first ``summary.json``, the folder's
    files that a previous run wrote and this kind of run writes are removed:
    those the previous ``summary.json`` lists under ``files``, those matching
    ``outputs`` (the names this kind of run can write), and temporaries left by
    a killed run. This run then rewrites those it writes, so at every moment the
    folder holds only this run's outputs (plus files udewalk never writes,
    which are left alone): a run without plots leaves no old plots beside its
    summary, an interrupted run no older ``replay.html``.
``"refuse"``
    :meth:`RunFolder.check` refuses a folder that holds such files.
"""

from __future__ import annotations

import contextlib
import fnmatch
import json
import os
import signal
import tempfile
import threading
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from types import FrameType
from typing import Any

from udewalk.errors import InvalidParameterError
from udewalk.io.atomic import (
    TEMP_PREFIX,
    atomic_path,
    is_temporary,
    write_json_atomic,
    write_npz_atomic,
)

#: Accepted values of ``RunFolder(overwrite_policy=...)``.
OVERWRITE_POLICIES = ("remove-stale", "refuse")
#: Outcome of the summary while the run goes on (never a final outcome).
RUNNING = "running"
_SIGNALS = ("SIGINT", "SIGTERM")


class RunFolder:
    """The output folder of one run.

    Args:
        path: The folder (created when the run starts).
        outputs: Names (``fnmatch`` patterns) of the files this kind of run
            writes, ``summary.json`` included; see the module docstring.
        overwrite_policy: ``"remove-stale"`` or ``"refuse"``.
        summary_name: Name of the summary file.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        outputs: Sequence[str] = ("summary.json",),
        overwrite_policy: str = "remove-stale",
        summary_name: str = "summary.json",
    ) -> None:
        if not isinstance(path, (str, os.PathLike)) or not str(path):
            raise InvalidParameterError("out", path, "must be a folder path")
        if overwrite_policy not in OVERWRITE_POLICIES:
            raise InvalidParameterError(
                "overwrite_policy", overwrite_policy, f"must be one of {list(OVERWRITE_POLICIES)}"
            )
        self.path = Path(path)
        self.outputs = tuple(outputs)
        self.overwrite_policy = overwrite_policy
        self.summary_name = summary_name
        self._header: dict[str, Any] = {}
        self._final = False
        self._guard: _SignalGuard | None = None
        self._interrupted_by: str | None = None

    @property
    def summary_path(self) -> Path:
        """Path of ``summary.json``."""
        return self.path / self.summary_name

    def check(self) -> Path:
        """Refuse an unusable folder before any work; return the path.

        Nothing is created (a probe file is created and removed in the nearest
        existing folder).

        Raises:
            InvalidParameterError: ``out`` is an existing file, lies inside a
                file, cannot be written, or (policy ``"refuse"``) holds a
                previous run's outputs.
        """
        path = self.path
        try:
            if path.exists() and not path.is_dir():
                raise InvalidParameterError("out", str(path), "is an existing file, not a folder")
            existing = path
            while not existing.exists():
                existing = existing.parent
        except OSError as exc:
            raise InvalidParameterError("out", str(path), f"cannot be used ({exc})") from None
        if not existing.is_dir():
            raise InvalidParameterError(
                "out", str(path), f"lies inside {existing}, which is a file, not a folder"
            )
        try:
            fd, probe = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}probe.", dir=existing)
            os.close(fd)
            os.unlink(probe)
        except OSError as exc:
            reason = exc.strerror or type(exc).__name__
            where = "" if existing == path else f" (its folder {existing})"
            raise InvalidParameterError(
                "out", str(path), f"cannot be written{where}: {reason}"
            ) from None
        if self.overwrite_policy == "refuse":
            previous = self.previous_outputs()
            if previous or self.summary_path.exists():
                names = sorted({p.name for p in previous} | {self.summary_name})
                raise InvalidParameterError(
                    "out",
                    str(path),
                    f"holds a previous run's outputs ({', '.join(names)}); "
                    "choose another folder or remove them",
                )
        return path

    def previous_outputs(self) -> list[Path]:
        """Files of the folder a previous run wrote that this kind of run writes.

        Those the previous summary lists under ``files`` (inside the folder),
        those matching ``outputs``, and leftover temporaries; the summary itself
        excluded. Sorted.
        """
        if not self.path.is_dir():
            return []
        found: set[Path] = set()
        for entry in self.path.iterdir():
            if not entry.is_file() or entry.name == self.summary_name:
                continue
            if is_temporary(entry) or any(fnmatch.fnmatch(entry.name, p) for p in self.outputs):
                found.add(entry)
        for listed in _listed_files(self.summary_path):
            candidate = self.path / Path(listed).name
            same_folder = Path(listed).parent in (Path("."), self.path)
            if same_folder and candidate.name != self.summary_name and candidate.is_file():
                found.add(candidate)
        return sorted(found)

    @contextlib.contextmanager
    def running(self, header: Mapping[str, Any]) -> Iterator[RunFolder]:
        """The run: ``summary.json`` first (``"running"``) and last (a final outcome).

        Writes ``{**header, "outcome": "running"}``, removes stale files (see
        the module docstring), and takes over SIGINT/SIGTERM for the run (main
        thread only). Leaving by an exception or a signal without a final
        :meth:`finish` writes ``{**header, "outcome": "error" | "interrupted",
        "failure": {...}}``; the exception is raised again.

        Args:
            header: What the summary says from the start (configuration).
        """
        self._header = dict(header)
        self._final = False
        guard = _SignalGuard.install()
        self._guard = guard
        try:
            stale = self.previous_outputs()
            self.path.mkdir(parents=True, exist_ok=True)
            write_json_atomic(self.summary_path, {**self._header, "outcome": RUNNING})
            for path in stale:
                path.unlink(missing_ok=True)
            yield self
            if not self._final:
                raise RuntimeError("the run ended without writing its final summary")
        except BaseException as exc:
            guard.deferring = True  # first: a second signal now must not cut the write
            if not self._final:
                self._write_final(self._ended_by(exc))
            raise
        finally:
            self._interrupted_by = guard.received
            self._guard = None
            guard.restore()
        guard.raise_pending()

    def finish(self, summary: Mapping[str, Any]) -> Path:
        """Write the final ``summary.json`` (signals deferred meanwhile); may be repeated.

        Raises:
            InvalidParameterError: ``summary`` has no final ``outcome``.
        """
        outcome = summary.get("outcome")
        if not isinstance(outcome, str) or outcome == RUNNING:
            raise InvalidParameterError(
                "summary.outcome", outcome, "a final summary needs a final outcome"
            )
        self._write_final(summary)
        return self.summary_path

    @contextlib.contextmanager
    def finalizing(self) -> Iterator[None]:
        """Defer SIGINT/SIGTERM inside the block (final writes cannot be cut).

        A signal received meanwhile is raised as :class:`KeyboardInterrupt`
        when the run ends (inside :meth:`running`), or at the end of the block
        otherwise.
        """
        guard = self._guard
        own = guard is None
        if guard is None:
            guard = _SignalGuard.install()
        was = guard.deferring
        guard.deferring = True
        try:
            yield
        finally:
            guard.deferring = was
            if own:
                guard.restore()
        if own:
            guard.raise_pending()

    def write_json(self, name: str, obj: Any) -> Path:
        """Strict JSON ``obj`` into the folder's file ``name``, atomically."""
        return write_json_atomic(self.path / name, obj)

    def write_npz(self, name: str, arrays: Mapping[str, Any]) -> Path:
        """Compressed npz of ``arrays`` into the folder's file ``name``, atomically."""
        return write_npz_atomic(self.path / name, arrays)

    @contextlib.contextmanager
    def atomic(self, name: str) -> Iterator[Path]:
        """A temporary path that replaces the folder's file ``name`` on success."""
        with atomic_path(self.path / name) as tmp:
            yield tmp

    def interruption(self, t: float | None = None) -> dict[str, Any]:
        """The ``failure`` of a summary whose run a signal stopped.

        ``{"signal": "SIGINT" | "SIGTERM", "message": "interrupted by SIGINT"}``,
        plus ``"t"`` (the run's last recorded time [s]) when given. The signal is
        the first SIGINT/SIGTERM this folder's run received (``SIGINT`` when it
        saw none: a ``KeyboardInterrupt`` raised otherwise).
        """
        guard = self._guard
        name = guard.received if guard is not None and guard.received else None
        if name is None and guard is not None and guard.pending:
            name = guard.pending[0]
        name = name or self._interrupted_by or "SIGINT"
        failure: dict[str, Any] = {"signal": name, "message": f"interrupted by {name}"}
        if t is not None:
            failure["t"] = float(t)
        return failure

    def _write_final(self, summary: Mapping[str, Any]) -> None:
        with self.finalizing():
            write_json_atomic(self.summary_path, summary)
            self._final = True

    def _ended_by(self, exc: BaseException) -> dict[str, Any]:
        summary = dict(self._header)
        if isinstance(exc, KeyboardInterrupt):
            summary["outcome"] = "interrupted"
            summary["failure"] = self.interruption()
        else:
            summary["outcome"] = "error"
            summary["failure"] = {"type": type(exc).__name__, "message": str(exc)}
        return summary


def _listed_files(summary: Path) -> list[str]:
    """The ``files`` a summary lists (a dict of paths or a list), [] if unreadable."""
    try:
        data = json.loads(summary.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return []
    files = data.get("files") if isinstance(data, dict) else None
    if isinstance(files, dict):
        files = list(files.values())
    if not isinstance(files, list):
        return []
    return [f for f in files if isinstance(f, str)]


class _SignalGuard:
    """SIGINT/SIGTERM handlers of a run: the first raises, later or deferred ones wait."""

    def __init__(self) -> None:
        self.deferring = False
        self.received: str | None = None  # name of the first signal
        self.pending: list[str] = []
        self._previous: dict[int, Any] = {}

    @classmethod
    def install(cls) -> _SignalGuard:
        guard = cls()
        if threading.current_thread() is not threading.main_thread():
            return guard  # signals only reach the main thread: nothing to guard
        for name in _SIGNALS:
            signum = getattr(signal, name, None)
            if signum is not None:
                guard._previous[signum] = signal.signal(signum, guard._handle)
        return guard

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        name = signal.Signals(signum).name
        if self.deferring or self.received is not None:
            self.pending.append(name)
            return
        self.received = name
        raise KeyboardInterrupt(name)

    def restore(self) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous = {}

    def raise_pending(self) -> None:
        """Raise a deferred signal as KeyboardInterrupt (once), unless one was raised."""
        if self.pending and self.received is None:
            self.received = self.pending[0]
            self.pending.clear()
            raise KeyboardInterrupt(self.received)
