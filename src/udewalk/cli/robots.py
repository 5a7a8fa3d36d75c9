"""``udewalk robots``: the shipped robot specs and what their models measure."""

from __future__ import annotations

import argparse
from typing import Any

from udewalk.io import dumps_strict


def register(sub: Any) -> None:
    """Add the ``robots`` subcommand."""
    p = sub.add_parser(
        "robots",
        help="list the robot specs (mass, DoF, CoM height, foot size)",
        description=(
            "Load each robot spec and print its mass, configuration size nq and DoF nv "
            "(free flyer included), nominal CoM height (spec) and the CoM height measured "
            "at the initial posture, foot rectangle and step-length limit."
        ),
    )
    p.add_argument("names", nargs="*", metavar="ROBOT", help="robots to list (default: all)")
    p.add_argument("--json", action="store_true", help="print one JSON list on stdout")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print one row (or JSON object) per robot."""
    from udewalk.robots import list_specs, load_robot, load_spec

    names = args.names or list_specs()
    specs = [load_spec(name) for name in names]  # bad names fail before any loading
    rows = [_row(load_robot(spec)) for spec in specs]
    if args.json:
        print(dumps_strict(rows))
        return 0
    header = (
        f"{'robot':<16}{'mass [kg]':>11}{'nq/nv':>8}{'CoM z spec [m]':>16}"
        f"{'CoM z q0 [m]':>14}{'foot L x W [m]':>17}{'max step [m]':>14}  urdf"
    )
    print(header)
    for r in rows:
        foot = f"{r['foot_length']:.3f} x {r['foot_width']:.3f}"
        print(
            f"{r['name']:<16}{r['mass']:>11.3f}{str(r['nq']) + '/' + str(r['nv']):>8}"
            f"{r['com_height_nominal']:>16.4f}{r['com_height_q0']:>14.4f}{foot:>17}"
            f"{r['max_step_length']:>14.3f}  {r['urdf']}"
        )
    return 0


def _row(robot: Any) -> dict[str, Any]:
    spec = robot.spec
    source = spec.urdf.example_robot_data or spec.urdf.file.name
    return {
        "name": robot.name,
        "mass": robot.mass,
        "nq": robot.nq,
        "nv": robot.nv,
        "n_joints": len(robot.joint_names),
        "com_height_nominal": spec.com_height,
        "com_height_q0": robot.com_height,
        "foot_length": robot.foot_length,
        "foot_width": robot.foot_width,
        "max_step_length": robot.max_step_length,
        "urdf": source,
        "spec_file": str(spec.source) if spec.source else None,
    }
