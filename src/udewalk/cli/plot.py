"""``udewalk plot DIR``: rebuild the plots of a saved walk from its trajectory.npz."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def register(subparsers: Any) -> None:
    """Add the ``plot`` subcommand."""
    p = subparsers.add_parser(
        "plot",
        help="rebuild the PNG plots of a saved walk (summary.json + trajectory.npz)",
        description=(
            "Read DIR/summary.json and DIR/trajectory.npz written by `udewalk walk --out DIR` "
            "and write the plots again (into DIR unless --to is given)."
        ),
    )
    p.add_argument("run", type=Path, metavar="DIR", help="the folder of a saved walk")
    p.add_argument(
        "--to", type=Path, default=None, metavar="OUT", help="where to write (default: DIR)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the plots; print one line per file."""
    from udewalk.experiments.saved_run import (
        load_run,
        pushes_from_summary,
    )
    from udewalk.experiments.walk_plots import write_run_figures

    saved = load_run(args.run)
    out = args.run if args.to is None else args.to
    summary, data = saved.summary, saved.data
    if len(data["t"]) < 2:
        print(f"udewalk plot: {args.run} has fewer than two ticks; nothing to plot")
        return 1
    pushes = pushes_from_summary(summary)
    robot, controller = summary.get("robot", "?"), summary.get("controller", "?")
    title = f"{robot} {controller} ({summary.get('plant', '?')})"
    names = [str(n) for n in data.get("joint_names", ())]
    geometry, adjusted = saved.footsteps()
    paths = write_run_figures(
        out,
        data,
        geometry,
        pushes,
        title,
        names,
        adjusted=adjusted,
    )
    for path in paths.values():
        print(path)
    return 0
