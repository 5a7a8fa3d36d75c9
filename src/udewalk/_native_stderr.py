"""Known noise of native libraries on file descriptor 2, dropped in one place."""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Iterator

#: PlaCo 0.10.2's ``HumanoidRobot`` constructor writes these on ``std::cerr`` for every
#: model without its optional frames (hips for the leg spacing, a head and camera for
#: ``camera_look_at``); udewalk uses neither feature.
PLACO_OPTIONAL_FRAME_WARNINGS = (
    "WARNING: Can't find trunk frames in the model",
    "WARNING: Can't find head frames in the model",
)


@contextlib.contextmanager
def dropped_stderr_lines(prefixes: tuple[str, ...]) -> Iterator[None]:
    """Run a block with fd 2 captured; write back every line not starting with ``prefixes``.

    Native code writes to fd 2 directly, below ``sys.stderr``; its other messages
    (errors) still reach the terminal, after the block.
    """
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):  # no real stderr: nothing to filter
        yield
        return
    sys.stderr.flush()
    saved = os.dup(fd)
    with tempfile.TemporaryFile() as captured:
        os.dup2(captured.fileno(), fd)
        try:
            yield
        finally:
            sys.stderr.flush()
            os.dup2(saved, fd)
            os.close(saved)
            captured.seek(0)
            lines = captured.read().decode("utf-8", errors="replace").splitlines(keepends=True)
            kept = "".join(line for line in lines if not line.startswith(prefixes))
            if kept:
                sys.stderr.write(kept)
                sys.stderr.flush()
