"""Trials for the sweep tests, importable by the Dask workers (their folder is on sys.path)."""

import os
from pathlib import Path

from udewalk.sweeps import run_trial


def raising_trial(setup):
    """Raises at 6 N, the LIPM trial otherwise."""
    if setup.force == 6.0:
        raise RuntimeError("constructed failure at 6 N")
    return run_trial(setup)


def dying_trial(setup):
    """Kills its worker process at 3 N the first time (a marker file remembers).

    A worker without the marker's path (one the nanny restarted) just runs the trial.
    """
    where = os.environ.get("UDEWALK_TEST_MARKER")
    marker = None if where is None else Path(where)
    if setup.force == 3.0 and marker is not None and not marker.exists():
        marker.write_text(str(os.getpid()))
        os._exit(1)
    return run_trial(setup)


def set_marker(path):
    """Tell this worker process where :func:`dying_trial`'s marker goes."""
    os.environ["UDEWALK_TEST_MARKER"] = str(path)
