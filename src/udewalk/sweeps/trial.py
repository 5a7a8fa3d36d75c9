"""What a worker runs for one trial: a plain setup in, a flat row of plain values out.

:func:`execute_trial` is the Dask task. It never raises for a failing trial: the
exception becomes the outcome ``"error"`` with its message, so one bad trial does
not stop a sweep (a worker that dies is another matter: Dask reschedules its
task on another worker). Robots and their capture-point bounds are cached per
worker process, not per trial.

The MuJoCo trial is today's push trial
(:func:`udewalk.experiments.push_search.push_trial`); the LIPM trial
(:func:`udewalk.metrics.push_search.lipm_push_trial`) holds the ZMP at the edge
of the robot's own support polygon, so its outcome switches at the exact bound.
"""

from __future__ import annotations

import json
import os
import socket
import time
from collections.abc import Callable, Mapping
from functools import lru_cache
from typing import Any

from udewalk.metrics.push_search import SINGLE_THREAD_ENV
from udewalk.sweeps.setup import TrialSetup, source_digest

#: Prefix of the metric columns (the rest of a row is setup, bounds and bookkeeping).
METRIC_PREFIX = "metric."

Trial = Callable[[TrialSetup], dict[str, Any]]


@lru_cache(maxsize=1024)
def _bounds(
    robot: str, phase: str, start: float | None, duration: float, body: str, direction_deg: float
) -> dict[str, Any]:
    """Capture-point bounds of a push, cached per worker process."""
    from dataclasses import asdict

    from udewalk.experiments.push import PushSetup
    from udewalk.experiments.push_search import push_bounds_of

    push = PushSetup(
        robot=robot, phase=phase, start=start, duration=duration, body=body,
        direction_deg=direction_deg,
    )  # fmt: skip
    return asdict(push_bounds_of(push))


def push_setup(setup: TrialSetup) -> Any:
    """The :class:`~udewalk.experiments.push.PushSetup` of a MuJoCo trial."""
    from udewalk.experiments.push import PushSetup

    extra: dict[str, Any] = {} if setup.recovery is None else {"recovery": setup.recovery}
    return PushSetup(
        robot=setup.robot,
        controller=setup.controller,
        force=setup.force,
        direction_deg=setup.direction_deg,
        duration=setup.duration,
        body=setup.body,
        phase=setup.phase,
        start=setup.start,
        stepping=setup.stepping == "on",
        **extra,
    )


def run_trial(setup: TrialSetup) -> dict[str, Any]:
    """Run one trial; ``{"outcome": ..., <metrics>, "bounds": {...}}`` (nested allowed)."""
    s = setup
    bounds = _bounds(s.robot, s.phase, s.start, s.duration, s.body, s.direction_deg)
    if setup.plant == "lipm":
        from udewalk.metrics.push_search import LipmPushSetup, lipm_push_trial

        lipm = LipmPushSetup(
            mass=bounds["mass"],
            com_height=bounds["com_height"],
            d_edge=bounds["edge_distance"],
            duration=setup.duration,
            push_height=bounds["push_height"],
        )
        result = lipm_push_trial(lipm, setup.force)
    else:
        from udewalk.experiments.push_search import push_trial

        result = push_trial(push_setup(setup), setup.force)
    return {**result, "bounds": bounds}


def execute_trial(trial: Trial, setup: Mapping[str, Any]) -> dict[str, Any]:
    """The Dask task: run ``trial`` on ``setup`` (a dict) and return the flat row.

    The row holds the setup, ``outcome``, ``error`` (the message, or None),
    ``wall_s``, ``worker``, the bounds (``bound_*``) and the flattened metrics
    (``metric.<name>``), every value a bool, float, str or None.
    """
    for name, value in SINGLE_THREAD_ENV.items():
        os.environ.setdefault(name, value)  # for workers not started by our cluster
    started = time.perf_counter()
    row: dict[str, Any] = dict(setup)
    try:
        result = dict(trial(TrialSetup.from_dict(dict(setup))))
        row["outcome"] = str(result.pop("outcome", "error"))
        row["error"] = None if row["outcome"] != "error" else str(result.get("error"))
    except Exception as exc:  # noqa: BLE001 - a failing trial is its outcome "error"
        result = {}
        row["outcome"] = "error"
        row["error"] = f"{type(exc).__name__}: {exc}"
    bounds = result.pop("bounds", None) or {}
    for name in ("exact", "exact_at_com", "impulsive", "edge_distance", "support"):
        row[f"bound_{name}"] = bounds.get(name)
    row.update(flatten(result, METRIC_PREFIX))
    row["wall_s"] = time.perf_counter() - started
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    row["udewalk_source_sha256"] = source_digest()
    return {k: plain(v) for k, v in row.items()}


def flatten(data: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested dicts as ``prefix + "a.b"`` keys."""
    out: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, f"{name}."))
        else:
            out[name] = value
    return out


def plain(value: Any) -> bool | float | str | None:
    """A column value: bool, float, str or None; sequences become their JSON text."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if hasattr(value, "item") and getattr(value, "ndim", 1) == 0:  # numpy scalar
        value = value.item()
        if isinstance(value, bool):
            return value
    if isinstance(value, (int, float)):
        return float(value)
    if hasattr(value, "tolist"):
        value = value.tolist()
    try:
        return json.dumps(value, allow_nan=True, default=str)
    except (TypeError, ValueError):
        return str(value)
