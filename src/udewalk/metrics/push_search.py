"""Search a push-force grid for the largest push recovered, without assuming monotonicity.

Whether a push is recovered is not monotonic in its force (a robot may fall at
340 N and recover at 350 N: a different step of the contact or of the QP), so a
bisection returns an arbitrary boundary. :func:`grid_search` runs every force of a
grid and states what it found:

- ``max_recovered_all_below``: the largest tried force such that it and every
  smaller tried force recovered (None when the smallest did not);
- ``first_failure``: the smallest tried force not recovered, with its outcome;
- every trial's force, outcome and figures.

Trials run in parallel processes (``spawn``, with ``OMP_NUM_THREADS=1`` and the
BLAS equivalents so that nested threads do not fight over the cores). A trial is
a plain picklable callable ``force -> dict`` with an ``"outcome"`` key, e.g.
``functools.partial(run_trial, setup)`` with ``setup`` a frozen dataclass of
numbers and strings, so that another executor (Dask) can send the same trials.
"""

from __future__ import annotations

import concurrent.futures
import math
import multiprocessing
import os
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from udewalk._validation import finite, non_negative, positive
from udewalk.errors import InvalidParameterError

#: Environment variables that limit a worker to one thread.
SINGLE_THREAD_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "NUMEXPR_NUM_THREADS": "1",
}

Trial = Callable[[float], dict[str, Any]]


@dataclass(frozen=True)
class PushTrial:
    """One force of the grid and what came of it.

    Attributes:
        force: Push force [N].
        outcome: The trial's ``"outcome"`` (``"error"`` when the trial raised).
        recovered: Whether the outcome counts as recovered.
        metrics: Everything the trial returned (or the error's message).
        wall_s: Wall time of the trial [s].
    """

    force: float
    outcome: str
    recovered: bool
    metrics: dict[str, Any]
    wall_s: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready fields."""
        return {
            "force": self.force,
            "outcome": self.outcome,
            "recovered": self.recovered,
            "wall_s": self.wall_s,
            "metrics": self.metrics,
        }


@dataclass(frozen=True)
class PushSearchResult:
    """The outcome of a grid search.

    Attributes:
        trials: Every trial, by increasing force.
        max_recovered_all_below: Largest tried force at and below which every
            tried force recovered [N]; None when the smallest failed.
        first_failure: Smallest tried force not recovered, or None.
        jobs: Worker processes used.
        wall_s: Wall time of the whole search [s].
    """

    trials: tuple[PushTrial, ...]
    max_recovered_all_below: float | None
    first_failure: PushTrial | None
    jobs: int
    wall_s: float

    @property
    def forces(self) -> tuple[float, ...]:
        """The tried forces [N], increasing."""
        return tuple(t.force for t in self.trials)

    @property
    def recovered_above_first_failure(self) -> tuple[float, ...]:
        """Forces recovered above the first failure [N] (the non-monotonic part)."""
        if self.first_failure is None:
            return ()
        return tuple(
            t.force for t in self.trials if t.recovered and t.force > self.first_failure.force
        )

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready fields."""
        return {
            "max_recovered_all_below": self.max_recovered_all_below,
            "first_failure": None
            if self.first_failure is None
            else {"force": self.first_failure.force, "outcome": self.first_failure.outcome},
            "recovered_above_first_failure": list(self.recovered_above_first_failure),
            "jobs": self.jobs,
            "wall_s": self.wall_s,
            "trials": [t.as_dict() for t in self.trials],
        }


def force_grid(upper: float, step: float = 10.0, lower: float = 0.0) -> tuple[float, ...]:
    """Forces ``lower, lower + step, ...`` up to and including ``upper`` [N] (rounded to 1 mN)."""
    lo = non_negative("lower", lower)
    hi = finite("upper", upper)
    h = positive("step", step)
    if hi < lo:
        raise InvalidParameterError("upper", upper, f"must be >= lower={lower}")
    n = int(math.floor((hi - lo) / h + 1e-9))
    return tuple(round(lo + k * h, 3) for k in range(n + 1))


def default_jobs() -> int:
    """The number of cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


@contextmanager
def _single_threaded_children() -> Iterator[None]:
    """Set :data:`SINGLE_THREAD_ENV` while worker processes are spawned (they inherit it)."""
    saved = {k: os.environ.get(k) for k in SINGLE_THREAD_ENV}
    os.environ.update(SINGLE_THREAD_ENV)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _run_one(trial: Trial, force: float) -> tuple[float, dict[str, Any], float, str | None]:
    """Run one trial, catching its exception (a trial's failure is an outcome)."""
    start = time.perf_counter()
    try:
        metrics = dict(trial(force))
        error = None
    except Exception as exc:  # noqa: BLE001 - recorded as the trial's outcome "error"
        metrics = {"outcome": "error", "error": f"{type(exc).__name__}: {exc}"}
        error = traceback.format_exc()
    return force, metrics, time.perf_counter() - start, error


def _is_recovered(metrics: dict[str, Any]) -> bool:
    return metrics.get("outcome") == "recovered"


def grid_search(
    trial: Trial,
    forces: Sequence[float],
    jobs: int | None = None,
    *,
    recovered: Callable[[dict[str, Any]], bool] = _is_recovered,
    on_trial: Callable[[PushTrial], None] | None = None,
) -> PushSearchResult:
    """Run ``trial`` at every force and summarise (module docstring).

    Args:
        trial: Picklable ``force -> dict`` with an ``"outcome"`` key.
        forces: Forces to try [N] (sorted and de-duplicated).
        jobs: Worker processes; None: the cores available; 1 runs in this process.
        recovered: Whether a trial's dict counts as recovered (default: its
            outcome is ``"recovered"``); called in this process.
        on_trial: Called in this process with each finished trial, as they finish
            (e.g. to write a row), in completion order.

    Raises:
        InvalidParameterError: No force, a negative or non-finite force, or bad ``jobs``.
    """
    grid = sorted({non_negative("forces", f) for f in forces})
    if not grid:
        raise InvalidParameterError("forces", list(forces), "needs at least one force")
    n_jobs = default_jobs() if jobs is None else jobs
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, int) or n_jobs < 1:
        raise InvalidParameterError("jobs", jobs, "must be a positive integer")
    n_jobs = min(n_jobs, len(grid))
    start = time.perf_counter()
    done: dict[float, PushTrial] = {}

    def record(force: float, metrics: dict[str, Any], wall: float) -> None:
        outcome = str(metrics.get("outcome", "error"))
        result = PushTrial(force, outcome, bool(recovered(metrics)), metrics, wall)
        done[force] = result
        if on_trial is not None:
            on_trial(result)

    if n_jobs == 1:
        for f in grid:
            force, metrics, wall, _ = _run_one(trial, f)
            record(force, metrics, wall)
    else:
        context = multiprocessing.get_context("spawn")
        with (
            _single_threaded_children(),
            concurrent.futures.ProcessPoolExecutor(n_jobs, mp_context=context) as pool,
        ):
            futures = [pool.submit(_run_one, trial, f) for f in grid]
            for future in concurrent.futures.as_completed(futures):
                force, metrics, wall, _ = future.result()
                record(force, metrics, wall)
    trials = tuple(done[f] for f in grid)
    return summarise(trials, n_jobs, time.perf_counter() - start)


def summarise(trials: Sequence[PushTrial], jobs: int, wall_s: float) -> PushSearchResult:
    """The search result of trials sorted by increasing force."""
    ordered = tuple(sorted(trials, key=lambda t: t.force))
    first_failure = next((t for t in ordered if not t.recovered), None)
    below = [t.force for t in ordered if first_failure is None or t.force < first_failure.force]
    return PushSearchResult(
        trials=ordered,
        max_recovered_all_below=max(below) if below else None,
        first_failure=first_failure,
        jobs=jobs,
        wall_s=wall_s,
    )


@dataclass(frozen=True)
class LipmPushSetup:
    """A cheap push trial: the LIPM with its ZMP held at the support edge.

    The pendulum starts at rest a distance ``d_edge`` inside the edge; its ZMP
    sits on the edge from the push start (the ankle strategy at its limit), and
    the push acts at ``push_height`` (None: the CoM height). The trial integrates
    ``x'' = omega^2 (x - e) + (h / z_c) F / m`` (semi-implicit Euler, ``dt``) for
    ``duration + settle`` and reports ``recovered`` when the capture point ends
    inside the edge, else ``fell``; :mod:`udewalk.metrics.capture_bounds` gives the
    force where this switches.

    Attributes:
        mass: [kg].
        com_height: ``z_c`` [m].
        d_edge: CoM-to-edge distance [m].
        duration: Push duration [s].
        push_height: ``h`` [m], None: ``z_c``.
        settle: Time simulated after the push [s].
        dt: Integration step [s].
    """

    mass: float = 30.0
    com_height: float = 0.7
    d_edge: float = 0.08
    duration: float = 0.1
    push_height: float | None = None
    settle: float = 1.0
    dt: float = 1e-4

    def __post_init__(self) -> None:
        for name in ("mass", "com_height", "d_edge", "duration", "settle", "dt"):
            positive(name, getattr(self, name))
        if self.push_height is not None:
            positive("push_height", self.push_height)


def lipm_push_trial(setup: LipmPushSetup, force: float) -> dict[str, Any]:
    """Run the :class:`LipmPushSetup` trial at ``force`` [N] (picklable with a partial)."""
    z_c = setup.com_height
    omega = math.sqrt(9.81 / z_c)
    h = z_c if setup.push_height is None else setup.push_height
    x, v = -setup.d_edge, 0.0  # relative to the edge
    n_push = int(round(setup.duration / setup.dt))
    n = n_push + int(round(setup.settle / setup.dt))
    for k in range(n):
        push = force if k < n_push else 0.0
        v += setup.dt * (omega**2 * x + (h / z_c) * push / setup.mass)
        x += setup.dt * v
    dcm = x + v / omega
    return {"outcome": "recovered" if dcm < 0.0 else "fell", "final_dcm_to_edge_m": dcm}


def recorded_trial(outcomes: tuple[tuple[float, str], ...], force: float) -> dict[str, Any]:
    """Replay a recorded outcome table ``((force, outcome), ...)`` (re-summarising a sweep)."""
    for f, outcome in outcomes:
        if abs(f - force) < 1e-9:
            return {"outcome": outcome}
    raise InvalidParameterError("force", force, "not in the recorded table")
