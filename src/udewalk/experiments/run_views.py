"""The views of a saved or finished run: its PNG plots and ``replay.html``.

It sits above :mod:`~udewalk.experiments.saved_run` (the run's data: arrays,
geometry, adjusted footsteps) and :mod:`~udewalk.experiments.walk_plots` (the
figures drawn from that data), which each stand on their own.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from udewalk.experiments.saved_run import WalkGeometry, adjusted_footsteps, write_run_replay
from udewalk.experiments.walk_plots import write_run_figures


def write_run_views(
    out: Path,
    robot: Any,
    data: dict[str, Any],
    reference: Any,
    pushes: Sequence[Any],
    *,
    title: str,
    replay_title: str,
    plots: bool = True,
    replay: bool = True,
    stepping: Any = None,
) -> dict[str, Path]:
    """The plots and ``replay.html`` of a walk or a push, by name (none under two ticks).

    Args:
        out: Output folder.
        robot: The loaded robot (joint names, meshes of the replay).
        data: The recorded arrays with the run's constants (``trajectory.npz``'s keys).
        reference: The planned ``WalkReference``.
        pushes: Plant pushes (shaded in the plots, arrows in the replay).
        title: Title prefix of the plots.
        replay_title: Title of the replay page.
        plots: Write the PNG plots (:func:`~udewalk.experiments.walk_plots.write_run_figures`).
        replay: Write ``replay.html``.
        stepping: A :class:`~udewalk.experiments.walk_plots.SteppingFigure` for
            ``stepping.png``, or None.
    """
    files: dict[str, Path] = {}
    if len(data["t"]) < 2:
        return files
    geometry = WalkGeometry.from_reference(reference)
    adjusted = adjusted_footsteps(None if stepping is None else stepping.summary, geometry)
    if plots:
        files.update(
            write_run_figures(
                out,
                data,
                reference,
                pushes,
                title,
                robot.joint_names,
                stepping=stepping,
                adjusted=adjusted,
            )
        )
    if replay:
        files["replay"] = write_run_replay(
            out / "replay.html", robot, data, geometry, pushes, replay_title, adjusted=adjusted
        )
    return files
