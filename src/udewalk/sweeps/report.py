"""What a sweep shows: per robot and controller a survival map, a table, a summary.

Trials are grouped by everything but direction and force
(:attr:`~udewalk.sweeps.setup.TrialSetup.group`). For each group and direction
the table gives ``max_recovered_all_below`` (the largest tried force at and
below which every tried force recovered; no monotonicity assumed,
:func:`udewalk.metrics.push_search.summarise`), the first failure and the
forces recovered above it, beside the exact capture-point (ankle) bound the
trials computed (:mod:`udewalk.metrics.capture_bounds`). The survival map is a
polar plot: angle = push direction, radius = force, colour = outcome, the
exact bound drawn as a line.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from udewalk.metrics.push_search import PushTrial, summarise
from udewalk.sweeps.setup import GROUP_FIELDS

#: Colour of each outcome on the survival map.
OUTCOME_COLOURS = {
    "recovered": "#2ca02c",
    "not_settled": "#ff7f0e",
    "fell": "#d62728",
    "qp_failed": "#9467bd",
    "error": "#7f7f7f",
}


def _group_of(row: Mapping[str, Any]) -> tuple[Any, ...]:
    return tuple(row.get(name) for name in GROUP_FIELDS)


def direction_table(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One entry per direction of one group's rows (module docstring)."""
    by_direction: dict[float, list[Mapping[str, Any]]] = {}
    for row in rows:
        by_direction.setdefault(float(row["direction_deg"]), []).append(row)
    table = []
    for direction in sorted(by_direction):
        trials = [
            PushTrial(
                force=float(r["force"]),
                outcome=str(r.get("outcome")),
                recovered=r.get("outcome") == "recovered",
                metrics={},
                wall_s=float(r.get("wall_s") or 0.0),
            )
            for r in by_direction[direction]
        ]
        search = summarise(trials, jobs=1, wall_s=0.0)
        exact = _first_number(r.get("bound_exact") for r in by_direction[direction])
        best = search.max_recovered_all_below
        counts: dict[str, int] = {}
        for t in trials:
            counts[t.outcome] = counts.get(t.outcome, 0) + 1
        table.append(
            {
                "direction_deg": direction,
                "trials": len(trials),
                "outcomes": dict(sorted(counts.items())),
                "max_recovered_all_below": best,
                "first_failure": None
                if search.first_failure is None
                else {
                    "force": search.first_failure.force,
                    "outcome": search.first_failure.outcome,
                },
                "recovered_above_first_failure": list(search.recovered_above_first_failure),
                "exact_bound": exact,
                "ratio_to_exact_bound": None
                if best is None or exact is None or exact <= 0
                else best / exact,
            }
        )
    return table


def _first_number(values: Iterable[Any]) -> float | None:
    for v in values:
        if isinstance(v, float) and math.isfinite(v):
            return v
    return None


def group_name(group: Mapping[str, Any]) -> str:
    """A file-name-safe name of a group (robot and controller first)."""
    robot = Path(str(group["robot"])).stem
    parts = [robot, str(group["controller"]), str(group["phase"])]
    if group.get("start") is not None:
        parts.append(f"t{group['start']:g}")
    parts += [f"{group['duration']:g}s", str(group["body"])]
    if group.get("plant") != "mujoco":
        parts.append(str(group["plant"]))
    if group.get("stepping") != "off":
        parts.append(f"stepping-{group['stepping']}")
    if group.get("recovery") is not None:
        parts.append(f"h{group['recovery']:g}")
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", "_".join(parts))


def survival_map(path: Path, group: Mapping[str, Any], rows: Sequence[Mapping[str, Any]]) -> Path:
    """Draw the polar survival map of one group into ``path`` (PNG, atomically)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from udewalk.io import atomic_path

    fig = plt.figure(figsize=(6.0, 6.4))
    ax = fig.add_subplot(projection="polar")
    for outcome in sorted({str(r.get("outcome")) for r in rows}):
        chosen = [r for r in rows if str(r.get("outcome")) == outcome]
        ax.scatter(
            [math.radians(float(r["direction_deg"])) for r in chosen],
            [float(r["force"]) for r in chosen],
            s=18,
            c=OUTCOME_COLOURS.get(outcome, "#000000"),
            label=f"{outcome} ({len(chosen)})",
            zorder=3,
        )
    bounds = {
        e["direction_deg"]: e["exact_bound"]
        for e in direction_table(rows)
        if e["exact_bound"] is not None
    }
    if bounds:
        angles = sorted(bounds)
        theta = [math.radians(a) for a in angles]
        radius = [bounds[a] for a in angles]
        if len(angles) > 2:  # a closed curve around the robot
            theta.append(theta[0] + 2 * math.pi)
            radius.append(radius[0])
        ax.plot(theta, radius, "k--", lw=1.2, label="exact ankle bound", zorder=2)
    ax.set_theta_zero_location("N")  # type: ignore[attr-defined]
    ax.set_title(
        f"{group['robot']} {group['controller']}, {group['phase']}, "
        f"{group['duration']:g} s push on {group['body']}\nradius: force [N]",
        fontsize=10,
    )
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.06), ncol=3, fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return path


def build_report(rows: Sequence[Mapping[str, Any]], out: Path, *, plots: bool = True) -> dict:
    """Group ``rows``, draw a survival map per group into ``out``; the groups' summary."""
    groups: dict[tuple[Any, ...], list[Mapping[str, Any]]] = {}
    for row in rows:
        groups.setdefault(_group_of(row), []).append(row)
    summary = []
    for key in sorted(groups, key=lambda g: tuple(str(x) for x in g)):
        group = dict(zip(GROUP_FIELDS, key, strict=True))
        name = group_name(group)
        entry: dict[str, Any] = {**group, "trials": len(groups[key])}
        if plots:
            file = f"survival_{name}.png"
            survival_map(out / file, group, groups[key])
            entry["plot"] = file
        entry["directions"] = direction_table(groups[key])
        summary.append(entry)
    return {"groups": summary}


def format_tables(report: Mapping[str, Any]) -> str:
    """The per-direction tables as text (one block per group)."""
    lines = []
    for g in report["groups"]:
        lines.append(
            f"{g['robot']} {g['controller']} {g['phase']} {g['duration']:g} s on {g['body']}"
            f" ({g['plant']}, stepping {g['stepping']}): {g['trials']} trials"
        )
        lines.append(
            f"  {'dir [deg]':>9} {'max_recovered_all_below [N]':>28} {'exact bound [N]':>16}"
            f" {'ratio':>6}  first failure"
        )
        for d in g["directions"]:
            best = (
                "-" if d["max_recovered_all_below"] is None else f"{d['max_recovered_all_below']:g}"
            )
            bound = "-" if d["exact_bound"] is None else f"{d['exact_bound']:.1f}"
            ratio = "-" if d["ratio_to_exact_bound"] is None else f"{d['ratio_to_exact_bound']:.2f}"
            ff = d["first_failure"]
            first = "none" if ff is None else f"{ff['force']:g} N {ff['outcome']}"
            above = d["recovered_above_first_failure"]
            if above:
                first += f" (recovered above it: {', '.join(f'{f:g}' for f in above)})"
            lines.append(f"  {d['direction_deg']:>9g} {best:>28} {bound:>16} {ratio:>6}  {first}")
    return "\n".join(lines)


def sweep_summary(
    store: Any, setups: Sequence[Any] | None, out: Path, *, plots: bool = True
) -> dict[str, Any]:
    """Report of the store's rows (those of ``setups`` only, when given) drawn into ``out``."""
    from udewalk.sweeps.setup import setup_key

    rows = store.rows()
    if setups is not None:
        keys = {setup_key(s) for s in setups}
        rows = [r for r in rows if r["key"] in keys]
    report = build_report(rows, out, plots=plots)
    outcomes: dict[str, int] = {}
    for r in rows:
        outcomes[str(r.get("outcome"))] = outcomes.get(str(r.get("outcome")), 0) + 1
    files = [g["plot"] for g in report["groups"] if "plot" in g]
    return {
        "trials_stored": len(rows),
        "outcomes": dict(sorted(outcomes.items())),
        "udewalk_versions": sorted({str(r.get("udewalk_version")) for r in rows}),
        # More than one: the rows were computed by different code (see setup.source_digest).
        "udewalk_source_sha256": sorted({str(r.get("udewalk_source_sha256")) for r in rows}),
        "trial_wall_s": sum(float(r.get("wall_s") or 0.0) for r in rows),
        **report,
        "files": files,
    }
