"""The README's standing-push table: force grids of 0.1 s trunk pushes on every robot.

For each robot, controller and direction this runs ``udewalk push --find-max``'s
force grid (every force tried, no monotonicity assumed; by default every 10 N,
every 1 N on the small humanoid, from 0 to 1.5x the exact capture-point bound)
and writes one JSON file per grid into ``--out``. A grid whose file exists is
not run again, so an interrupted run resumes where it stopped. At the end the
table is printed in Markdown and written to ``table.md``.

Usage::

    python scripts/push_figures.py --out out/push_figures --jobs 2
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

from udewalk.io import dumps_strict, write_text_atomic

#: Grid step [N] per robot: 10 N is ~5 % of Talos' or G1's bound, 1 N of the small humanoid's.
DEFAULT_STEPS = {"talos": 10.0, "g1": 10.0, "small_humanoid": 1.0}


def run_grid(robot: str, controller: str, direction: float, jobs: int, stepping: str | None):
    """One force grid of a 0.1 s trunk push, standing; its JSON-ready result."""
    from udewalk.experiments.push import PushSetup
    from udewalk.experiments.push_search import find_max_push_grid

    fields = {f.name for f in dataclasses.fields(PushSetup)}
    extra = {"stepping": stepping == "on"} if stepping is not None and "stepping" in fields else {}
    setup = PushSetup(
        robot=robot, controller=controller, direction_deg=direction, duration=0.1, **extra
    )
    name = Path(robot).stem  # a spec given by path steps as its shipped robot
    found = find_max_push_grid(setup, step=DEFAULT_STEPS.get(name, 10.0), jobs=jobs)
    return found.as_dict()


def table(rows: list[dict]) -> str:
    """Markdown table of the grids."""
    lines = [
        "| robot | controller | direction [deg] | max_recovered_all_below [N] | "
        "first failure | recovered above it | exact bound [N] | ratio | trials | wall [s] |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        best = r["max_recovered_all_below"]
        first = r["first_failure"]
        ratio = r["ratio_to_exact_bound"]
        above = r.get("recovered_above_first_failure") or []
        lines.append(
            f"| {r['setup']['robot']} | {r['setup']['controller']} | "
            f"{r['setup']['direction_deg']:g} | {'none' if best is None else f'{best:.0f}'} | "
            + ("none" if first is None else f"{first['force']:.0f} N {first['outcome']}")
            + f" | {', '.join(f'{f:.0f}' for f in above) or '-'} | "
            f"{r['capture_point_bounds']['exact']:.1f} | "
            f"{'-' if ratio is None else f'{ratio:.2f}'} | {len(r['trials'])} | "
            f"{r['wall_s']:.0f} |"
        )
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=["small_humanoid", "g1", "talos"])
    parser.add_argument("--controllers", nargs="+", default=["ude-sfc", "sfc"])
    parser.add_argument("--directions", nargs="+", type=float, default=[0.0, 90.0, 180.0])
    parser.add_argument("--jobs", type=int, default=2, help="parallel trials")
    parser.add_argument("--stepping", choices=("on", "off"), default=None)
    parser.add_argument("--out", type=Path, default=Path("out/push_figures"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for robot in args.robots:
        for controller in args.controllers:
            for direction in args.directions:
                path = args.out / f"{robot}_{controller}_{direction:g}.json"
                if not path.exists():
                    start = time.perf_counter()
                    row = run_grid(robot, controller, direction, args.jobs, args.stepping)
                    write_text_atomic(path, dumps_strict(row))
                    print(
                        f"{path.name}: {row['max_recovered_all_below']} N "
                        f"({time.perf_counter() - start:.0f} s)",
                        file=sys.stderr,
                    )
                rows.append(json.loads(path.read_text()))
    text = table(rows)
    write_text_atomic(args.out / "table.md", text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
