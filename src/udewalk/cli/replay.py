"""``udewalk replay DIR``: rebuild replay.html of a saved walk from its trajectory.npz."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def register(subparsers: Any) -> None:
    """Add the ``replay`` subcommand."""
    p = subparsers.add_parser(
        "replay",
        help="rebuild replay.html of a saved walk (summary.json + trajectory.npz)",
        description=(
            "Read DIR/summary.json and DIR/trajectory.npz written by `udewalk walk --out DIR` "
            "and write the self-contained meshcat replay again (DIR/replay.html unless "
            "--to is given). The robot's meshes come from its spec."
        ),
    )
    p.add_argument("run", type=Path, metavar="DIR", help="the folder of a saved walk")
    p.add_argument(
        "--robot",
        default=None,
        help="robot name or spec file (default: the summary's robot)",
    )
    p.add_argument(
        "--to",
        type=Path,
        default=None,
        metavar="FILE.html",
        help="output file (default: DIR/replay.html)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the replay; print its path and size."""
    from udewalk.errors import InvalidParameterError
    from udewalk.experiments.saved_run import (
        load_run,
        pushes_from_summary,
        write_run_replay,
    )
    from udewalk.experiments.walk import load_walk_robot

    saved = load_run(args.run)
    summary, data = saved.summary, saved.data
    if data["q"].ndim != 2 or data["q"].shape[1] == 0:
        raise InvalidParameterError(
            "run", str(args.run), "has no whole-body configurations (a LIPM-only walk)"
        )
    robot = load_walk_robot(args.robot if args.robot is not None else summary["robot"])
    if data["q"].shape[1] != robot.model.nq:
        raise InvalidParameterError(
            "robot", robot.name, f"has nq={robot.model.nq}, the run's q has {data['q'].shape[1]}"
        )
    out = args.run / "replay.html" if args.to is None else args.to
    geometry, adjusted = saved.footsteps()
    path = write_run_replay(
        out,
        robot,
        data,
        geometry,
        pushes_from_summary(summary),
        title=f"udewalk walk: {robot.name}, {summary.get('controller', '?')}",
        adjusted=adjusted,
    )
    print(f"{path} ({path.stat().st_size / 1e6:.1f} MB)")
    return 0
