"""``udewalk sweep``: a grid of push trials on Dask, stored trial by trial, with survival maps."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from udewalk.control import CONTROLLER_KINDS
from udewalk.errors import InvalidParameterError
from udewalk.io import dumps_strict

#: Grid flags and the :class:`~udewalk.sweeps.SweepGrid` axis each one sets.
_AXES = {
    "robot": "robot",
    "controller": "controller",
    "stepping": "stepping",
    "phase": "phase",
    "start": "start",
    "direction": "direction_deg",
    "force": "force",
    "duration": "duration",
    "body": "body",
    "plant": "plant",
    "recovery": "recovery",
}


def register(subparsers: Any) -> None:
    """Add the ``sweep`` subcommand."""
    p = subparsers.add_parser(
        "sweep",
        help="run a grid of push trials on Dask and draw survival maps",
        description=(
            "Run every push of a grid (robots x controllers x phases x directions x forces "
            "x durations x bodies), one Dask task per trial, on a local cluster (localhost "
            "only) or an existing one (--scheduler). Each finished trial is stored at once "
            "(Parquet, keyed by a hash of its setup): a rerun runs only the missing trials. "
            "Writes per robot and controller a survival map and a table of "
            "max_recovered_all_below per direction, and summary.json."
        ),
    )
    p.add_argument("--config", type=Path, help="TOML grid file ([sweep] table); flags override")
    p.add_argument("--robot", nargs="+", help="robot names or spec file paths")
    p.add_argument(
        "--controller", nargs="+", choices=CONTROLLER_KINDS, help="CoM controllers to sweep"
    )
    p.add_argument(
        "--stepping", nargs="+", choices=("off", "on"), help="reactive stepping (default: off)"
    )
    p.add_argument(
        "--phase", nargs="+", choices=("standing", "walking"), help="push phases to sweep"
    )
    p.add_argument("--start", nargs="+", type=float, help="push starts [s] (default: the trial's)")
    p.add_argument("--direction", nargs="+", type=float, help="push directions [deg], 0 forward")
    p.add_argument("--force", nargs="+", type=float, help="push forces [N]")
    p.add_argument("--duration", nargs="+", type=float, help="push durations [s]")
    p.add_argument("--body", nargs="+", help="bodies pushed (default: trunk)")
    p.add_argument(
        "--plant",
        nargs="+",
        choices=("mujoco", "lipm"),
        help="mujoco (default) or lipm (the LIPM with its ZMP at the support edge)",
    )
    p.add_argument("--recovery", type=float, help="horizon after the push [s]")
    p.add_argument(
        "--workers", type=int, default=None, help="local worker processes (default: cores)"
    )
    p.add_argument("--scheduler", help="address of an existing Dask scheduler (tcp:// or tls://)")
    p.add_argument(
        "--security", type=Path, help="Dask config file (YAML) with the TLS settings of --scheduler"
    )
    p.add_argument("--retry-errors", action="store_true", help="run again trials stored as error")
    p.add_argument("--no-plots", action="store_true", help="summary and tables only")
    p.add_argument("--out", type=Path, help="sweep folder (store, plots, summary.json)")
    p.add_argument("--report", type=Path, metavar="DIR", help="redraw the report of a sweep folder")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def grid_from_args(args: argparse.Namespace) -> Any:
    """The grid of ``--config`` with the flags given on top."""
    from udewalk.sweeps import SweepGrid, read_grid_table

    axes: dict[str, Any] = {} if args.config is None else read_grid_table(args.config)
    for flag, axis in _AXES.items():
        value = getattr(args, flag)
        if value is not None:
            axes[axis] = value
    if "robot" not in axes:
        raise InvalidParameterError("robot", None, "give --robot or a --config with robot")
    return SweepGrid.from_mapping(axes, "sweep")


def run(args: argparse.Namespace) -> int:
    """Run the sweep (or redraw a report); exit 0 when no trial ended in error, else 1."""
    if args.report is not None:
        return _report(args)
    if args.out is None:
        raise InvalidParameterError("out", None, "give --out DIR (or --report DIR)")
    from udewalk.io import RunFolder
    from udewalk.sweeps import ResultStore, load_security, run_sweep, sweep_summary

    grid = grid_from_args(args)
    setups = grid.setups()
    security = load_security(args.security) if args.scheduler is not None else None
    folder = RunFolder(args.out, outputs=("summary.json", "survival_*.png"))
    header = {"command": "sweep", "grid": _grid_dict(grid), "store": str(args.out / "store")}
    store = ResultStore(args.out / "store")
    with folder.running(header), _progress_bar() as progress:
        result = run_sweep(
            setups,
            store,
            workers=args.workers,
            scheduler=args.scheduler,
            security=security,
            retry_errors=args.retry_errors,
            on_progress=progress,
        )
        with folder.finalizing():
            summary = sweep_summary(store, setups, args.out, plots=not args.no_plots)
            folder.finish({**header, **result.as_dict(), **summary, "outcome": "completed"})
    _print(args, {**header, **result.as_dict(), **summary}, result.as_dict())
    return 0 if result.trials_failed == 0 else 1


def _report(args: argparse.Namespace) -> int:
    from udewalk.io import write_json_atomic
    from udewalk.sweeps import ResultStore, sweep_summary

    folder: Path = args.report
    store = ResultStore(folder / "store")
    if not store.path.is_dir():
        raise InvalidParameterError("report", str(folder), "holds no sweep store (store/)")
    summary = sweep_summary(store, None, folder, plots=not args.no_plots)
    counts = {
        "trials_total": summary["trials_stored"],
        "trials_run": 0,
        "trials_reused": summary["trials_stored"],
        "trials_failed": summary["outcomes"].get("error", 0),
        "store": str(store.path),
    }
    full = {"command": "sweep --report", **counts, **summary, "outcome": "completed"}
    write_json_atomic(folder / "summary.json", full)
    _print(args, full, counts)
    return 0 if counts["trials_failed"] == 0 else 1


def _grid_dict(grid: Any) -> dict[str, Any]:
    from dataclasses import asdict

    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(grid).items()}


def _print(args: argparse.Namespace, summary: dict[str, Any], counts: dict[str, Any]) -> None:
    if args.json:
        sys.stdout.write(dumps_strict(summary) + "\n")
        return
    from udewalk.sweeps import format_tables

    sys.stdout.write(format_tables(summary) + "\n")
    sources = summary.get("udewalk_source_sha256", [])
    if len(sources) > 1:
        sys.stdout.write(
            f"note: the rows were computed by {len(sources)} versions of the udewalk sources "
            "(udewalk_source_sha256); rerun with a fresh --out to compare like with like\n"
        )
    sys.stdout.write(
        f"trials: {counts['trials_total']} total, {counts['trials_run']} run, "
        f"{counts['trials_reused']} reused, {counts['trials_failed']} failed (error); "
        f"store: {counts['store']}\n"
    )


class _progress_bar:  # noqa: N801 - used as a context manager like a function
    """A tqdm bar on stderr (a terminal only): done / failed / running and the ETA."""

    def __init__(self) -> None:
        self._bar: Any = None

    def __enter__(self) -> _progress_bar:
        return self

    def __call__(self, p: Any) -> None:
        if not sys.stderr.isatty():
            return
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(total=p.total, unit="trial", file=sys.stderr, dynamic_ncols=True)
        self._bar.n = p.done
        self._bar.set_postfix(failed=p.failed, running=p.running, refresh=False)
        self._bar.refresh()

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.close()
