"""``udewalk robot init URDF`` and ``udewalk robot check SPEC``: a robot of your own.

``init`` writes a starter spec guessed from the URDF alone
(:func:`udewalk.robots.spec_init.starter_spec`); ``check`` builds every model
from a spec and stands the robot in MuJoCo (:func:`udewalk.experiments.robot_check.check_spec`).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from udewalk.io import dumps_strict


def register(sub: Any) -> None:
    """Add the ``robot`` subcommand and its ``init`` and ``check`` actions."""
    p = sub.add_parser(
        "robot",
        help="onboard a robot: a starter spec from a URDF (init), every model checked (check)",
        description=(
            "udewalk robot init URDF writes a starter spec from the URDF alone; "
            "udewalk robot check SPEC builds the Pinocchio, PlaCo and MuJoCo models, "
            "reports each problem with where it is and its fix, and stands the robot "
            "for 2 s in MuJoCo."
        ),
    )
    actions = p.add_subparsers(dest="action", required=True, parser_class=type(p))
    init = actions.add_parser(
        "init",
        help="write a starter spec from a URDF",
        description=(
            "Guess a spec from the URDF: sole frames, foot rectangle, trunk, a bent-knee "
            "posture found by IK with the soles flat and level under the trunk, the CoM "
            "height measured there; each guess is commented in the file."
        ),
    )
    init.add_argument("urdf", metavar="URDF", help="the robot's URDF file")
    init.add_argument(
        "--out",
        dest="spec_out",  # not ``out``: the CLI checks an ``out`` as a run folder
        metavar="SPEC.toml",
        default=None,
        help="where to write the spec (default: print it on stdout)",
    )
    init.add_argument("--name", default=None, help="robot name (default: the URDF's)")
    init.add_argument(
        "--com-height",
        type=float,
        default=None,
        help="CoM height of the posture [m] (default: 0.96 of the straight-leg height)",
    )
    init.add_argument("--force", action="store_true", help="overwrite an existing SPEC.toml")
    init.set_defaults(func=run_init)

    check = actions.add_parser(
        "check",
        help="build every model of a spec and stand the robot in MuJoCo",
        description=(
            "Build the Pinocchio, PlaCo and MuJoCo models of a spec and report each problem "
            "(what, where, fix): meshes MuJoCo cannot read (converted to STL in the cache), "
            "bad inertias (repaired in the cache or refused), masses, soles not flat under "
            "the trunk, asymmetries, missing limits. Exit 0 only when every model builds "
            "and the robot stands 2 s in MuJoCo with its feet flat."
        ),
    )
    check.add_argument("spec", metavar="SPEC", help="a spec file's path or a shipped robot")
    check.add_argument(
        "--no-stand", action="store_true", help="build the models only (skip the 2 s stand)"
    )
    check.add_argument("--json", action="store_true", help="print the report as JSON")
    check.set_defaults(func=run_check)


def run_init(args: argparse.Namespace) -> int:
    """Write (or print) the starter spec; exit 0."""
    from udewalk.errors import InvalidParameterError
    from udewalk.io import write_bytes_atomic
    from udewalk.robots.spec_init import starter_spec

    out = Path(args.spec_out) if args.spec_out else None
    if out is not None:
        if out.suffix != ".toml":
            raise InvalidParameterError("--out", args.spec_out, "must end in .toml")
        if out.exists() and not args.force:
            raise InvalidParameterError("--out", args.spec_out, "exists (use --force)")
    start = time.perf_counter()
    result = starter_spec(
        args.urdf,
        name=args.name,
        com_height=args.com_height,
        spec_dir=out.parent if out is not None else None,
    )
    if out is None:
        sys.stdout.write(result.text)
        for line in result.warnings:  # stdout is the spec
            print(f" warning: {line}", file=sys.stderr)
        return 0
    write_bytes_atomic(out, result.text.encode())
    missing = f"; missing limits: {len(result.missing_limits)}" if result.missing_limits else ""
    left, right = result.left, result.right
    foot = f"foot {left.length:.3f} x {left.width:.3f} m"
    if result.per_foot:
        foot = (
            f"feet {left.length:.3f} x {left.width:.3f} / {right.length:.3f} x {right.width:.3f} m"
        )
    print(
        f"wrote {out}: soles {left.link} / {right.link}, {foot}, trunk {result.trunk_link}, "
        f"com_height {result.com_height:.4f} m ({time.perf_counter() - start:.1f} s){missing}"
    )
    for line in result.warnings:
        print(f" warning: {line}")
    return 0


def run_check(args: argparse.Namespace) -> int:
    """Print the findings; exit 0 when everything builds and the robot stands."""
    from udewalk.experiments.robot_check import check_spec

    report = check_spec(args.spec, stand=not args.no_stand)
    if args.json:
        print(dumps_strict(report.to_dict()))
    else:
        for finding in report.findings:
            print(finding.line())
        print(report.summary())
    return 0 if report.ok else 1
