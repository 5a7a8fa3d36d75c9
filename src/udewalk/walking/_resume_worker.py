"""The child process of :class:`~udewalk.walking.resume_planning.ProcessResumePlanner`.

Run as ``python -m udewalk.walking._resume_worker REQUEST_FD RESULT_FD``: reads a
:class:`~udewalk.walking.resume_planning.PlannerSetup`, builds its planner, then
answers each ``(id, ResumeRequest)`` with ``(id, ResumeResult)`` until its
request pipe closes.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import sys
import traceback
from multiprocessing.connection import Connection


def serve(requests: Connection, results: Connection) -> None:
    """Answer the requests of ``requests`` on ``results`` until end-of-file."""
    from udewalk.walking.resume_planning import ResumeResult, plan_resumed

    try:
        setup = requests.recv()
        folder = requests.recv()
    except EOFError:
        return
    planner, failure = None, None
    try:
        planner = setup.build()
    except Exception as exc:  # noqa: BLE001 - sent back as the plan's failure
        failure = f"the resume planning process could not build its planner: {exc!r}"
    while True:
        try:
            ident, request = requests.recv()
        except EOFError:  # the parent closed the pipe, or is gone: so is its folder
            shutil.rmtree(folder, ignore_errors=True)
            return
        if planner is None:
            result = ResumeResult(None, failure, 0.0)
        else:
            try:
                result = plan_resumed(planner, request)
            except Exception:  # noqa: BLE001 - a bug, reported as a failed plan
                result = ResumeResult(None, traceback.format_exc(limit=4), 0.0)
        if result.reference is not None:
            result.reference.store_poses(folder)
        try:
            results.send((ident, result))
        except OSError:  # the parent is gone
            return


def main(argv: list[str]) -> int:
    """Serve on the two file descriptors of ``argv``."""
    from udewalk.walking.resume_planning import CHILD_NICENESS

    with contextlib.suppress(OSError):  # a planner behind the control loop, never before it
        os.nice(CHILD_NICENESS)
    requests = Connection(int(argv[0]), writable=False)
    results = Connection(int(argv[1]), readable=False)
    with contextlib.suppress(KeyboardInterrupt):  # Ctrl-C reaches the whole process group
        serve(requests, results)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
