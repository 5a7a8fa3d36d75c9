"""Push-recovery sweeps on Dask: a grid of plain trial setups, a result store that loses nothing.

>>> from udewalk.sweeps import ResultStore, SweepGrid, run_sweep
>>> grid = SweepGrid(robot=("small_humanoid",), direction_deg=(0, 90), force=(0, 10))
>>> run = run_sweep(grid.setups(), ResultStore("out/sweep/store"), workers=2)  # doctest: +SKIP

- :class:`TrialSetup`: one trial as numbers and strings; :func:`setup_key` its
  store key (setup, robot spec contents, udewalk version).
- :func:`execute_trial`: the Dask task (a raising trial is the outcome ``error``).
- :class:`ResultStore`: one Parquet row per trial, written as results arrive.
- :func:`run_sweep`: the trials the store lacks, on a local cluster (localhost
  only) or an existing scheduler (TLS through Dask's security settings).
- :func:`sweep_summary`: survival maps, per-direction ``max_recovered_all_below``.
"""

from udewalk.sweeps.grid import SweepGrid, read_grid_table
from udewalk.sweeps.report import build_report, direction_table, format_tables, sweep_summary
from udewalk.sweeps.runner import (
    SweepProgress,
    SweepRun,
    load_security,
    local_cluster,
    open_client,
    run_sweep,
)
from udewalk.sweeps.setup import TRIAL_PLANTS, TrialSetup, identity, robot_digest, setup_key
from udewalk.sweeps.store import ResultStore
from udewalk.sweeps.trial import execute_trial, run_trial

__all__ = [
    "TRIAL_PLANTS",
    "ResultStore",
    "SweepGrid",
    "SweepProgress",
    "SweepRun",
    "TrialSetup",
    "build_report",
    "direction_table",
    "execute_trial",
    "format_tables",
    "identity",
    "load_security",
    "local_cluster",
    "open_client",
    "read_grid_table",
    "robot_digest",
    "run_sweep",
    "run_trial",
    "setup_key",
    "sweep_summary",
]
