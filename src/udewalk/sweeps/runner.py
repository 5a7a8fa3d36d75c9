"""Run a sweep's missing trials on Dask, one task per trial, rows stored as they arrive.

By default a :class:`distributed.LocalCluster` of ``workers`` single-threaded
processes is started for the sweep, its scheduler and workers listening on
127.0.0.1 only and its dashboard off. ``scheduler="tls://host:port"`` (or
``tcp://``) runs the same tasks on an existing cluster; its certificates come
from Dask's configuration (``distributed.comm.tls``) or from a Dask config
file given as ``security`` (YAML, read with ``yaml.safe_load``).

The client writes each row the moment its result arrives
(:meth:`~udewalk.sweeps.store.ResultStore.write`), so a killed sweep keeps
every finished trial, and a rerun submits only the keys the store lacks. A
trial that raises is stored as ``error`` by the task itself; a worker that dies
has its task rescheduled by Dask (up to ``distributed.scheduler.allowed-failures``
times; beyond, the trial is stored as ``error`` naming the killed workers).
"""

from __future__ import annotations

import contextlib
import logging
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from udewalk.errors import InvalidParameterError, MissingOptionalDependencyError
from udewalk.sweeps.setup import TrialSetup, identity, setup_key
from udewalk.sweeps.store import ResultStore
from udewalk.sweeps.trial import SINGLE_THREAD_ENV, Trial, execute_trial, flatten, run_trial


@dataclass
class SweepProgress:
    """Counts of a running sweep (passed to the progress callback).

    Attributes:
        total: Trials the sweep has to run in this call.
        done: Finished (any outcome).
        failed: Finished with outcome ``error``.
        running: Submitted and not finished, at most the worker count.
        elapsed_s: Wall time since the first submission [s].
    """

    total: int
    done: int = 0
    failed: int = 0
    running: int = 0
    elapsed_s: float = 0.0


@dataclass(frozen=True)
class SweepRun:
    """What a call of :func:`run_sweep` did.

    Attributes:
        trials_total: Distinct trials of the grid.
        trials_run: Trials run by this call.
        trials_reused: Trials found in the store.
        trials_failed: Trials of the grid whose stored outcome is ``error``.
        trials_failed_run: Of those, run by this call.
        store: The store's folder.
        workers: Workers of the cluster (0 when nothing had to run).
        scheduler: The scheduler's address (None when nothing had to run).
        wall_s: Wall time [s].
        setup_s: Of which starting or connecting the cluster [s].
    """

    trials_total: int
    trials_run: int
    trials_reused: int
    trials_failed: int
    trials_failed_run: int
    store: Path
    workers: int
    scheduler: str | None
    wall_s: float
    setup_s: float
    outcomes: dict[str, int] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready fields."""
        return {
            "trials_total": self.trials_total,
            "trials_run": self.trials_run,
            "trials_reused": self.trials_reused,
            "trials_failed": self.trials_failed,
            "trials_failed_run": self.trials_failed_run,
            "store": str(self.store),
            "workers": self.workers,
            "scheduler": self.scheduler,
            "wall_s": self.wall_s,
            "cluster_setup_s": self.setup_s,
            "outcomes": dict(sorted(self.outcomes.items())),
        }


def _distributed() -> Any:
    try:
        import distributed
    except ImportError:  # pragma: no cover - a dependency
        raise MissingOptionalDependencyError("dask[distributed]", "udewalk sweep") from None
    return distributed


def load_security(path: str | Path | None) -> Any:
    """Dask ``Security`` from a Dask config file (YAML), or from Dask's config when None.

    The file is Dask's own format, e.g.::

        distributed:
          comm:
            require-encryption: true
            tls:
              ca-file: ca.pem
              client: {cert: client.pem, key: client-key.pem}
    """
    distributed = _distributed()
    if path is None:
        return distributed.Security()
    import dask
    import yaml

    file = Path(path)
    try:
        config = yaml.safe_load(file.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise InvalidParameterError("security", str(path), f"cannot be read ({exc})") from None
    if not isinstance(config, dict):
        raise InvalidParameterError("security", str(path), "is not a Dask config mapping")
    with dask.config.set(flatten(config)):  # dotted keys: merged into Dask's config, not over it
        return distributed.Security()


@contextlib.contextmanager
def open_client(
    workers: int | None = None,
    scheduler: str | None = None,
    security: Any = None,
    connect_timeout: float = 30.0,
) -> Iterator[Any]:
    """A Dask client: on a new local cluster (localhost only), or on ``scheduler``.

    Args:
        workers: Local worker processes (None: the cores); ignored with ``scheduler``.
        scheduler: Address of an existing scheduler.
        security: ``distributed.Security`` (None: Dask's configuration).
        connect_timeout: How long to try reaching ``scheduler`` [s].

    Raises:
        InvalidParameterError: ``scheduler`` cannot be reached, or needs TLS
            settings that are missing.
    """
    distributed = _distributed()
    if scheduler is not None:
        try:
            client = _new_client(
                distributed, scheduler, security=security, timeout=f"{connect_timeout}s"
            )
        except TypeError as exc:  # distributed's word for a tls:// address without a context
            raise InvalidParameterError(
                "scheduler",
                scheduler,
                f"needs TLS settings (--security FILE or Dask config): {exc}",
            ) from None
        except (OSError, TimeoutError) as exc:
            raise InvalidParameterError(
                "scheduler", scheduler, f"cannot be reached ({exc})"
            ) from None
        try:
            yield client
        finally:
            client.close()
        return
    with local_cluster(workers) as cluster:
        client = _new_client(distributed, cluster)
        try:
            yield client
        finally:
            client.close()


_CLIENT_ATTEMPTS = 3


def _new_client(distributed: Any, address: Any, **kwargs: Any) -> Any:
    """``distributed.Client(address, **kwargs)``, retried when its IO-loop thread starts late.

    distributed 2026.11.0 (``utils.LoopRunner._start_unlocked``) waits a fixed 10 s
    for the client's new IO-loop thread to run and then fails with a bare
    ``AssertionError``; on a loaded 2-core machine that thread can start later
    (seen once in CI). Nothing has been connected at that point, so a new
    attempt is safe.
    """
    for attempt in range(1, _CLIENT_ATTEMPTS + 1):
        try:
            return distributed.Client(address, **kwargs)
        except AssertionError:
            if attempt == _CLIENT_ATTEMPTS:
                raise
            logging.getLogger(__name__).warning(
                "Dask client IO loop did not start within 10 s (attempt %d); retrying", attempt
            )
    raise AssertionError("unreachable")  # pragma: no cover


@contextlib.contextmanager
def local_cluster(workers: int | None = None, **kwargs: Any) -> Iterator[Any]:
    """A ``LocalCluster`` of single-threaded worker processes on 127.0.0.1, no dashboard.

    Args:
        workers: Worker processes (None: the cores).
        **kwargs: More ``LocalCluster`` arguments (e.g. ``protocol``, ``security``).
    """
    distributed = _distributed()
    from udewalk.metrics.push_search import default_jobs

    n = default_jobs() if workers is None else workers
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise InvalidParameterError("workers", workers, "must be a positive integer")
    options: dict[str, Any] = {
        "n_workers": n,
        "threads_per_worker": 1,
        "processes": True,
        "host": "127.0.0.1",
        "scheduler_port": 0,
        "dashboard_address": "127.0.0.1:0",  # its HTTP server (health, no bokeh) on localhost
        "worker_dashboard_address": None,
        "env": dict(SINGLE_THREAD_ENV),
        "silence_logs": logging.ERROR,
        **kwargs,
    }
    cluster = distributed.LocalCluster(**options)
    try:
        yield cluster
    finally:
        cluster.close()


def row_of(setup: TrialSetup, key: str, result: dict[str, Any]) -> dict[str, Any]:
    """A stored row: the key and identity first, then what the task returned."""
    ident = identity(setup)
    return {"key": key, **ident, **{k: v for k, v in result.items() if k not in ident}}


def run_sweep(
    setups: Sequence[TrialSetup],
    store: ResultStore,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    security: Any = None,
    trial: Trial = run_trial,
    retry_errors: bool = False,
    on_progress: Callable[[SweepProgress], None] | None = None,
    connect_timeout: float = 30.0,
) -> SweepRun:
    """Run the trials of ``setups`` the store lacks (module docstring).

    Args:
        setups: The grid's trials (duplicates counted once).
        store: Where rows go and which keys exist.
        workers: Local worker processes (None: the cores).
        scheduler: Address of an existing Dask scheduler instead.
        security: ``distributed.Security`` for ``scheduler``.
        trial: ``TrialSetup -> dict`` run by the workers (picklable).
        retry_errors: Run again the trials stored as ``error``.
        on_progress: Called (in this process) after each finished trial.
        connect_timeout: How long to try reaching ``scheduler`` [s].
    """
    start = time.perf_counter()
    by_key = {setup_key(s): s for s in setups}
    stored = store.keys()
    if retry_errors and stored:
        stored -= {r["key"] for r in store.rows() if r.get("outcome") == "error"}
    missing = [k for k in by_key if k not in stored]
    setup_s, n_workers, address = 0.0, 0, None
    failed_run = 0
    if missing:
        with open_client(workers, scheduler, security, connect_timeout) as client:
            setup_s = time.perf_counter() - start
            info = client.scheduler_info()
            n_workers, address = len(info.get("workers", {})), info.get("address")
            failed_run = _run_missing(client, missing, by_key, store, trial, n_workers, on_progress)
    store.compact()
    outcomes: dict[str, int] = {}
    for row in store.rows():
        if row["key"] in by_key:
            outcome = str(row.get("outcome"))
            outcomes[outcome] = outcomes.get(outcome, 0) + 1
    return SweepRun(
        trials_total=len(by_key),
        trials_run=len(missing),
        trials_reused=len(by_key) - len(missing),
        trials_failed=outcomes.get("error", 0),
        trials_failed_run=failed_run,
        store=store.path,
        workers=n_workers,
        scheduler=address,
        wall_s=time.perf_counter() - start,
        setup_s=setup_s,
        outcomes=outcomes,
    )


def _run_missing(
    client: Any,
    missing: list[str],
    by_key: dict[str, TrialSetup],
    store: ResultStore,
    trial: Trial,
    n_workers: int,
    on_progress: Callable[[SweepProgress], None] | None,
) -> int:
    """Submit one task per missing key and store each row as it arrives; errors counted."""
    distributed = _distributed()
    futures = {}
    for key in missing:
        future = client.submit(
            execute_trial, trial, by_key[key].as_dict(), key=f"udewalk-trial-{key}", pure=False
        )
        futures[future] = key
    progress = SweepProgress(total=len(missing), running=min(n_workers, len(missing)))
    t0 = time.perf_counter()
    if on_progress is not None:
        on_progress(progress)
    for future, result in distributed.as_completed(futures, with_results=True, raise_errors=False):
        key = futures.pop(future)
        setup = by_key[key]
        if isinstance(result, BaseException):  # the task itself failed: a worker died
            result = {
                **setup.as_dict(),
                "outcome": "error",
                "error": f"{type(result).__name__}: {result}",
            }
        row = row_of(setup, key, result)
        store.write(row)
        progress.done += 1
        progress.failed += row.get("outcome") == "error"
        progress.running = min(n_workers, len(futures))
        progress.elapsed_s = time.perf_counter() - t0
        if on_progress is not None:
            on_progress(progress)
    return progress.failed
