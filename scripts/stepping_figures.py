"""The reactive-stepping figures of the README: force grids with stepping on and off.

For each robot, phase (standing, walking: a push at the middle of the walk's second
single support), controller (UDE+SFC, SFC), direction and stepping (on, off), this
runs the force grid of ``udewalk push --find-max`` (every force tried, no
monotonicity assumed; 0.1 s trunk pushes) and writes one JSON file per grid into
``--out``; a grid whose file exists is not run again (an interrupted run resumes).
Then it prints the Markdown table of ``max_recovered_all_below`` (on, off, their
ratio, the exact capture-point bound) and writes ``table.md`` and two pictures:

- ``stepping_<robot>.png``: per phase and direction, ``max_recovered_all_below``
  with stepping on and off, UDE+SFC and SFC side by side, the exact bound marked
  (every grid of the robot found in ``--out``, from this run or earlier ones);
- ``stepping_capture_point.png`` (``--trace``): one recovered standing trial, the
  capture point against the support polygon of the soles in contact over time
  (per axis) and from above, with the footsteps planned and landed.

``--sustained`` adds the sustained lateral push while walking (60 N for 3 s)
with the estimate in the step prediction, without it, and without stepping.

Usage::

    python scripts/stepping_figures.py --robots talos --out out/stepping --jobs 2 \\
        --img docs/img --trace
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from udewalk.io import dumps_strict, write_text_atomic

#: Directions [deg] per phase: walking, 90 pushes toward the stance foot of the
#: second single support and 270 away from it.
DIRECTIONS = {"standing": (0.0, 90.0, 180.0), "walking": (0.0, 90.0, 270.0)}


def parse_forces(text: str) -> list[float]:
    """``"lo:hi:step"`` [N] -> the forces lo, lo + step, ... hi."""
    lo, hi, step = (float(x) for x in text.split(":"))
    return [round(float(f), 3) for f in np.arange(lo, hi + 1e-9, step)]


def run_grid(
    robot: str,
    phase: str,
    controller: str,
    direction: float,
    stepping: bool,
    forces: list[float],
    jobs: int,
) -> dict[str, Any]:
    """One force grid; its JSON-ready result."""
    from udewalk.experiments.push import PushSetup
    from udewalk.experiments.push_search import find_max_push_grid

    setup = PushSetup(
        robot=robot,
        controller=controller,
        direction_deg=direction,
        duration=0.1,
        phase=phase,
        stepping=stepping,
    )
    return find_max_push_grid(setup, forces, jobs=jobs).as_dict()


def _best(grid: dict[str, Any]) -> float | None:
    best = grid["max_recovered_all_below"]
    return None if best is None else float(best)


def table(rows: list[dict[str, Any]]) -> str:
    """Markdown table: per case, ``max_recovered_all_below`` on and off."""
    lines = [
        "| robot | phase | controller | direction [deg] | stepping on [N] | stepping off [N] "
        "| on / off | exact bound [N] | on / bound | steps taken at the largest on |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        on, off, bound = _best(r["on"]), _best(r["off"]), r["on"]["capture_point_bounds"]["exact"]

        def n(x: float | None) -> str:
            return "none" if x is None else f"{x:.0f}"

        ratio = "-" if not on or not off else f"{on / off:.2f}"
        to_bound = "-" if not on or not bound else f"{on / bound:.2f}"
        steps = "-"
        for trial in r["on"]["trials"]:
            if on is not None and trial["force"] == on:
                steps = str(trial["metrics"].get("stepping", {}).get("steps_taken", "-"))
        more = [
            f"{t['force']:.0f}"
            for t in r["on"]["trials"]
            if t["recovered"] and on is not None and t["force"] > on
        ]
        lines.append(
            f"| {r['robot']} | {r['phase']} | {r['controller']} | {r['direction']:g} | {n(on)}"
            + (f" (also {', '.join(more)})" if more else "")
            + f" | {n(off)} | {ratio} | {bound:.1f} | {to_bound} | {steps} |"
        )
    return "\n".join(lines)


def collect_rows(folder: Path, robot: str) -> list[dict[str, Any]]:
    """Every on/off pair of grids of ``robot`` found in ``folder`` (any run's)."""
    pairs: dict[tuple[str, str, float], dict[str, Any]] = {}
    for path in sorted(folder.glob(f"{robot}_*.json")):
        grid = json.loads(path.read_text())
        setup = grid.get("setup", {})
        if setup.get("robot") != robot or "stepping" not in setup:
            continue
        key = (setup["phase"], setup["controller"], float(setup["direction_deg"]))
        row = pairs.setdefault(
            key, {"robot": robot, "phase": key[0], "controller": key[1], "direction": key[2]}
        )
        row["on" if setup["stepping"] else "off"] = grid
    return [r for r in pairs.values() if "on" in r and "off" in r]


def bar_figure(rows: list[dict[str, Any]], robot: str, path: Path) -> None:
    """Per phase and direction: stepping on / off for each controller, the bound marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    mine = [r for r in rows if r["robot"] == robot]
    phases = sorted({r["phase"] for r in mine}, key=list(DIRECTIONS).index)
    fig, axes = plt.subplots(1, len(phases), figsize=(6.5 * len(phases), 4.2), squeeze=False)
    colours = {("ude-sfc", True): "#1f77b4", ("ude-sfc", False): "#9ecae1"}
    colours |= {("sfc", True): "#d62728", ("sfc", False): "#fcae91"}
    for ax, phase in zip(axes[0], phases, strict=True):
        cases = [r for r in mine if r["phase"] == phase]
        directions = sorted({r["direction"] for r in cases})
        controllers = sorted({r["controller"] for r in cases}, reverse=True)
        width = 0.8 / (2 * len(controllers))
        for i, direction in enumerate(directions):
            k = 0
            for controller in controllers:
                found = [r for r in cases if r["direction"] == direction]
                found = [r for r in found if r["controller"] == controller]
                if not found:
                    continue
                row = found[0]
                for on in (True, False):
                    value = _best(row["on" if on else "off"]) or 0.0
                    x = i - 0.4 + (k + 0.5) * width
                    label = f"{controller} stepping {'on' if on else 'off'}" if i == 0 else None
                    ax.bar(x, value, width, color=colours[(controller, on)], label=label)
                    ax.text(x, value, f"{value:.0f}", ha="center", va="bottom", fontsize=7)
                    k += 1
                bound = row["on"]["capture_point_bounds"]["exact"]
                ax.hlines(bound, i - 0.4, i + 0.4, colors="k", linestyles="--", linewidth=1)
        ax.plot([], [], "k--", linewidth=1, label="exact ankle bound (stepping off)")
        ax.set_xticks(range(len(directions)), [f"{d:g} deg" for d in directions])
        ax.set_ylabel("max_recovered_all_below [N]")
        ax.set_title(f"{robot} {phase}, 0.1 s trunk push")
        ax.set_ylim(0.0, 1.35 * ax.get_ylim()[1])
        ax.legend(fontsize=7, loc="upper center", ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def capture_point_trial(robot_name: str, force: float, direction: float) -> dict[str, Any]:
    """One standing push with stepping, recorded: time, capture point, soles in contact,
    the stepping log and the outcome."""
    from udewalk.experiments.push import STANDING_SETTLING_TIME, PushSetup
    from udewalk.metrics.balance import BalanceCriteria
    from udewalk.plants.mujoco_plant import MujocoPlant
    from udewalk.robots import load_robot
    from udewalk.runner import Scenario, run
    from udewalk.walking import WalkingConfig, WalkingController

    robot = load_robot(robot_name)
    setup = PushSetup(robot=robot_name, force=force, direction_deg=direction, duration=0.1)
    end = setup.push_start + setup.duration
    controller = WalkingController(
        robot,
        WalkingConfig(
            steps=0,
            settling_time=STANDING_SETTLING_TIME,
            com_height=robot.com_height,
            stepping=True,
        ),
    )
    plant = MujocoPlant(robot, setup.schedule())
    scenario = Scenario(
        duration=end, balance_from=end, criteria=BalanceCriteria(horizon=4.0), name="push"
    )
    result = run(controller, plant, scenario)
    data = result.recorder.arrays()
    assert controller.stepping is not None
    return {
        "robot": robot,
        "omega": controller.params.omega,
        "outcome": result.outcome,
        "t": np.asarray(data["t"]),
        "com": np.asarray(data["com"]),
        "soles": np.asarray(data["T_world_soles"]),
        "contact": np.asarray(data["feet_in_contact"]),
        "push": np.asarray(data["push_force"]),
        "steps": controller.stepping.steps,
        "force": force,
        "direction": direction,
    }


def capture_point_figure(trial: dict[str, Any], path: Path) -> None:
    """The capture point against the support polygon of the soles in contact."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from udewalk.planning.support_polygon import foot_rectangle

    robot = trial["robot"]
    t, com, soles, contact = trial["t"], trial["com"], trial["soles"], trial["contact"]
    v = np.gradient(com[:, :2], t, axis=0)
    xi = com[:, :2] + v / trial["omega"]
    length, width = robot.foot_length, robot.foot_width
    lo = np.full((t.size, 2), np.nan)
    hi = np.full((t.size, 2), np.nan)
    for k in range(t.size):
        corners = [foot_rectangle(soles[k, i], length, width) for i in range(2) if contact[k, i]]
        if corners:
            pts = np.concatenate(corners)
            lo[k], hi[k] = pts.min(axis=0), pts.max(axis=0)
    pushed = np.linalg.norm(trial["push"][:, :2], axis=1) > 0
    fig = plt.figure(figsize=(12, 6.5))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.5, 1))
    for row, axis in enumerate("xy"):
        ax = fig.add_subplot(grid[row, 0])
        ax.fill_between(
            t, lo[:, row], hi[:, row], color="0.85", step="mid", label="soles in contact"
        )
        ax.plot(t, xi[:, row], color="C3", label="capture point (measured)")
        ax.plot(t, com[:, row], color="C0", linewidth=0.8, label="CoM")
        if pushed.any():
            ax.axvspan(t[pushed][0], t[pushed][-1], color="C1", alpha=0.25, label="push")
        for step in trial["steps"]:
            ax.axvline(step["t"], color="k", linewidth=0.6, linestyle=":")
            ax.axvline(step["t_touchdown"], color="k", linewidth=0.6)
        ax.set_ylabel(f"{axis} [m]")
        ax.set_xlim(t[pushed][0] - 0.2 if pushed.any() else t[0], t[-1])
        if row == 0:
            ax.set_title(
                f"{robot.name} standing, {trial['force']:.0f} N x 0.1 s at "
                f"{trial['direction']:g} deg: {trial['outcome']} "
                "(dotted: step planned, solid: touchdown)",
                fontsize=9,
            )
            ax.legend(fontsize=7, loc="upper left")
        else:
            ax.set_xlabel("t [s]")
    ax = fig.add_subplot(grid[:, 1])
    start = soles[0]
    for i, colour in ((0, "C0"), (1, "C3")):
        c = foot_rectangle(start[i], length, width)
        ax.fill(c[:, 0], c[:, 1], facecolor="none", edgecolor=colour, linestyle="--")
    for step in trial["steps"]:
        colour = "C0" if step["swing"] == "left" else "C3"
        for key, style in (("planned", ":"), ("landed", "-")):
            if step.get(key) is None:
                continue
            T = np.eye(4)
            T[:2, 3] = step[key]
            c = foot_rectangle(T, length, width)
            ax.fill(c[:, 0], c[:, 1], facecolor="none", edgecolor=colour, linestyle=style)
        ax.annotate(step["kind"], step["landed"] or step["planned"], fontsize=7)
    ax.plot(xi[:, 0], xi[:, 1], color="C3", linewidth=1, label="capture point")
    ax.plot(com[:, 0], com[:, 1], color="C0", linewidth=0.8, label="CoM")
    ax.plot([], [], "k--", label="soles at the start")
    ax.plot([], [], "k:", label="step planned")
    ax.plot([], [], "k-", label="step landed")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("from above (blue left, red right)", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def sustained_trials(robot: str, force: float, duration: float) -> dict[str, Any]:
    """A sustained lateral push while walking: d_hat in the prediction, without, no stepping."""
    from udewalk.experiments.push import PushSetup, run_push

    out: dict[str, Any] = {}
    for label, stepping, use_d_hat in (
        ("stepping, d_hat in the prediction", True, True),
        ("stepping, without d_hat", True, False),
        ("no stepping", False, False),
    ):
        setup = PushSetup(
            robot=robot,
            force=force,
            direction_deg=90.0,
            duration=duration,
            phase="walking",
            stepping=stepping,
            use_d_hat=use_d_hat,
        )
        result = run_push(setup).to_dict()
        out[label] = {
            "outcome": result["outcome"],
            "fall": result["fall"],
            "steps_taken": result["stepping"].get("steps_taken", 0),
        }
        print(f"sustained {force:g} N x {duration:g} s, {label}: {out[label]}", flush=True)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=["talos"])
    parser.add_argument("--phases", nargs="+", default=["standing"], choices=list(DIRECTIONS))
    parser.add_argument("--controllers", nargs="+", default=["ude-sfc", "sfc"])
    parser.add_argument(
        "--directions", nargs="+", type=float, default=None, help="default: per phase"
    )
    parser.add_argument("--forces", default="0:700:50", help="lo:hi:step [N] standing")
    parser.add_argument("--walking-forces", default="0:400:50", help="lo:hi:step [N] walking")
    parser.add_argument("--jobs", type=int, default=2, help="parallel trials")
    parser.add_argument("--out", type=Path, default=Path("out/stepping_figures"))
    parser.add_argument("--img", type=Path, default=None, help="folder of the PNGs")
    parser.add_argument(
        "--trace", action="store_true", help="the capture-point picture of one trial"
    )
    parser.add_argument("--trace-force", type=float, default=450.0)
    parser.add_argument("--trace-direction", type=float, default=0.0)
    parser.add_argument("--sustained", action="store_true", help="60 N x 3 s lateral, walking")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    img = args.img or args.out
    img.mkdir(parents=True, exist_ok=True)
    rows = []
    for robot in args.robots:
        for phase in args.phases:
            forces = parse_forces(args.forces if phase == "standing" else args.walking_forces)
            for controller in args.controllers:
                for direction in args.directions or DIRECTIONS[phase]:
                    row: dict[str, Any] = {
                        "robot": robot,
                        "phase": phase,
                        "controller": controller,
                        "direction": direction,
                    }
                    for on in (True, False):
                        name = f"{robot}_{phase}_{controller}_{direction:g}_{'on' if on else 'off'}"
                        path = args.out / f"{name}.json"
                        if path.exists():
                            grid = json.loads(path.read_text())
                        else:
                            grid = run_grid(
                                robot, phase, controller, direction, on, forces, args.jobs
                            )
                            write_text_atomic(path, dumps_strict(grid))
                        row["on" if on else "off"] = grid
                        print(
                            f"{name}: {grid['max_recovered_all_below']} N ({grid['wall_s']:.0f} s)",
                            flush=True,
                        )
                    rows.append(row)
        found = collect_rows(args.out, robot)
        if found:
            bar_figure(found, robot, img / f"stepping_{robot}.png")
    text = table(rows)
    write_text_atomic(args.out / "table.md", text + "\n")
    print(text)
    if args.trace:
        trial = capture_point_trial(args.robots[0], args.trace_force, args.trace_direction)
        capture_point_figure(trial, img / "stepping_capture_point.png")
        print(f"capture point trace: {trial['outcome']}, steps {len(trial['steps'])}")
    if args.sustained:
        sustained = sustained_trials(args.robots[0], 60.0, 3.0)
        write_text_atomic(args.out / "sustained.json", dumps_strict(sustained))
    return 0


if __name__ == "__main__":
    sys.exit(main())
