"""``udewalk paper``: Section 5 of the paper and its Table 2."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import Any

from udewalk.io import dumps_strict


def register(sub: Any) -> None:
    """Add the ``paper`` subcommand."""
    from udewalk.experiments.paper import DEFAULT_READING, READINGS

    p = sub.add_parser(
        "paper",
        help="reproduce Section 5 of the paper (Table 2, Figs. 3-5)",
        description=(
            "Simulate the SFC and UDE+SFC on the 3D-LIPM with Table 1's parameters and "
            "d_x = 200 sin 4t, d_y = 200 cos 4t, print Table 2 beside the paper's values "
            "and write Figs. 3, 4 and 5 as PNG files."
        ),
    )
    p.add_argument("--out", type=Path, default=Path("out/paper"), help="folder for the figures")
    p.add_argument(
        "--reading",
        choices=sorted(READINGS),
        default=DEFAULT_READING,
        help="how the open parts of the paper are read (default: %(default)s)",
    )
    p.add_argument("--settling-time", type=float, help="override the reading's settling time [s]")
    p.add_argument(
        "--feedforward",
        choices=("acceleration", "velocity"),
        help="override the reading's feed-forward term of eq. (8)",
    )
    p.add_argument(
        "--estimator-start",
        choices=("at-rest", "eq20"),
        help="override the reading's initial UDE estimate",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--no-figures", action="store_true", help="do not write the PNG files")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the reproduction and print it."""
    from udewalk.experiments.paper import AXES, DESIGNS, PAPER_TABLE2, READINGS, reproduce

    reading = READINGS[args.reading]
    overrides = {
        "settling_time": args.settling_time,
        "feedforward": args.feedforward,
        "estimator_start": args.estimator_start,
    }
    overrides = {k: v for k, v in overrides.items() if v is not None}
    if overrides:
        changed = ", ".join(f"{k}={v}" for k, v in overrides.items())
        reading = dataclasses.replace(
            reading, name=f"{reading.name}+custom", description=f"{reading.name} with {changed}"
        )
        reading = dataclasses.replace(reading, **overrides)
    result = reproduce(reading)
    figures = [] if args.no_figures else _figures(result, args.out)
    if args.json:
        out = result.to_json()
        out["figures"] = [str(f) for f in figures]
        sys.stdout.write(dumps_strict(out) + "\n")
        return 0
    g = result.gains
    print(f"udewalk paper: Section 5, reading '{result.reading.name}'")
    print(f"  {result.reading.description}")
    print(
        f"  k1 = {g.k1:.6g} 1/s^2, k2 = {g.k2:.6g} 1/s "
        f"(omega_n = {g.natural_frequency:.4g} rad/s), "
        f"tau = {result.scenario.filter_time_constant} s, N = {result.scenario.n_samples} "
        f"at {result.scenario.dt} s"
    )
    exact, disc = result.table2("exact"), result.table2("discrete")
    rel, rel_d = result.relative_difference("exact"), result.relative_difference("discrete")
    print("\nTable 2: e_RMS [m]   exact = continuous closed loop solved exactly, 1 kHz = sampled")
    print(
        f"  {'design':8} {'axis':4} {'paper':>8} {'exact':>9} {'diff':>7} {'1 kHz':>9} {'diff':>7}"
    )
    for d in DESIGNS:
        for a in AXES:
            print(
                f"  {d.upper().replace('_', '+'):8} {a:4} {PAPER_TABLE2[d][a]:8.4f} "
                f"{exact[d][a]:9.5f} {rel[d][a]:+7.1%} {disc[d][a]:9.5f} {rel_d[d][a]:+7.1%}"
            )
    dv = result.discrete_vs_exact()
    print(
        f"\n1 kHz against exact: max |x_1kHz - x_exact| = {dv['max_position_difference_m']:.3g} m, "
        f"largest e_RMS difference {dv['max_relative_rms_difference']:.1%}"
    )
    for f in figures:
        print(f"wrote {f}")
    return 0


def _figures(result: Any, out: Path) -> list[Path]:
    from udewalk.experiments.paper_figures import write_paper_figures

    return write_paper_figures(result, out)
