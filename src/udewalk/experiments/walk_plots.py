"""Figures of a walk (matplotlib, Agg backend): CoM, ZMP in time and from above, d and d_hat,
the capture point against the support, CoM and base height, base orientation, joints
against their limits.

A walk on a rigid-body plant adds the foot contact forces against the friction
cone, each foot's CoP against its sole rectangle, and the joint torques against
their limits (:func:`write_dynamics_plots`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from udewalk.experiments.saved_run import (
    AdjustedFootstep,
    WalkGeometry,
    abandoned_footsteps,
    capture_point,
    followed_geometry,
)
from udewalk.io import atomic_path
from udewalk.planning.base import WalkReference
from udewalk.plants.push import Push

_AXES = ("x", "y")

#: Every plot a run can write (:func:`write_run_figures`), for its folder's stale-file list.
PLOT_FILES = (
    "com.png",
    "zmp.png",
    "zmp_top.png",
    "disturbance.png",
    "capture_point.png",
    "com_height.png",
    "base_orientation.png",
    "joints.png",
    "contact_forces.png",
    "cop.png",
    "torques.png",
    "stepping.png",
)


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _shade_pushes(ax: Any, pushes: Sequence[Push]) -> None:
    for i, push in enumerate(pushes):
        ax.axvspan(
            push.start, push.end, color="tab:red", alpha=0.15, label="push" if i == 0 else None
        )


def _shade_supports(ax: Any, geometry: WalkGeometry, axis: int, t_end: float) -> None:
    """Each phase's support polygon extent along ``axis`` until ``t_end`` [s] (a
    standing plan's last phase has no end), darker in double support."""
    labelled: set[bool] = set()
    for phase in geometry.phases:
        lo, hi = float(phase.vertices[:, axis].min()), float(phase.vertices[:, axis].max())
        ax.fill_between(
            [phase.t_start, min(phase.t_end, t_end)],
            lo,
            hi,
            color="tab:gray",
            alpha=0.35 if phase.is_double else 0.2,
            lw=0,
            label=None
            if phase.is_double in labelled
            else ("support, double" if phase.is_double else "support, single"),
        )
        labelled.add(phase.is_double)


class SteppingFigure(NamedTuple):
    """What ``stepping.png`` draws beyond the run's arrays.

    Attributes:
        summary: :func:`~udewalk.walking.stepping.stepping_summary` of the run.
        followed: The reference followed at the end (a recovery step's), or None.
    """

    summary: dict[str, Any]
    followed: WalkReference | None


def write_run_figures(
    out_dir: Path,
    data: dict[str, NDArray[Any]],
    reference: WalkReference | WalkGeometry,
    pushes: Sequence[Push],
    title: str,
    joint_names: Sequence[str],
    *,
    stepping: SteppingFigure | None = None,
    adjusted: Sequence[AdjustedFootstep] = (),
) -> dict[str, Path]:
    """Every plot of a run (a walk's or a push's), by name (the file's stem).

    :func:`write_walk_plots` (``adjusted``: the recovery steps its top view shows
    against the plan); on a rigid-body plant (``tau`` recorded) also
    :func:`write_dynamics_plots`; ``stepping.png`` when ``stepping`` is given
    and ``reference`` is the plan itself.
    """
    paths = write_walk_plots(out_dir, data, reference, pushes, title, adjusted=adjusted)
    if "tau" in data:
        paths += write_dynamics_plots(out_dir, data, joint_names, pushes, title)
    if stepping is not None and not isinstance(reference, WalkGeometry):
        paths.append(
            write_stepping_plot(
                out_dir, data, reference, stepping.summary, title, stepping.followed
            )
        )
    return {path.stem: path for path in paths}


def _contact_switches(data: dict[str, NDArray[Any]]) -> NDArray[np.float64]:
    """Times [s] at which a foot touched down or lifted off (measured contact)."""
    contact = np.asarray(data["feet_in_contact"], dtype=bool)
    changed = np.any(contact[1:] != contact[:-1], axis=1)
    return np.asarray(data["t"][1:][changed])


def write_walk_plots(
    out_dir: Path,
    data: dict[str, NDArray[Any]],
    reference: WalkReference | WalkGeometry,
    pushes: Sequence[Push],
    title: str,
    *,
    adjusted: Sequence[AdjustedFootstep] = (),
) -> list[Path]:
    """Write ``com.png``, ``zmp.png``, ``zmp_top.png``, ``disturbance.png``,
    ``capture_point.png``, ``com_height.png``, ``base_orientation.png`` (when the run
    has whole-body configurations) and ``joints.png`` (when it also has the joint
    limits).

    Args:
        out_dir: Output folder.
        data: The recorded arrays (``trajectory.npz``'s keys).
        reference: The planned walk, or its supports and footsteps read back.
        pushes: The pushes of the run (shaded in time plots).
        title: Figure title prefix.
        adjusted: Recovery steps (:func:`~udewalk.experiments.saved_run.adjusted_footsteps`):
            the top view draws each filled with an orange edge, the plan's footsteps
            it left dashed.

    Returns:
        The files written.
    """
    plt = _pyplot()
    out_dir.mkdir(parents=True, exist_ok=True)
    t = data["t"]
    geometry = (
        reference if isinstance(reference, WalkGeometry) else WalkGeometry.from_reference(reference)
    )
    supports = followed_geometry(geometry, data, adjusted)  # after a recovery: the run's
    paths: list[Path] = []

    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    error_mm = 1e3 * (data["com"][:, :2] - data["com_ref"][:, :2])
    for i in range(2):
        axes[2].plot(t, error_mm[:, i], lw=1.0, label=f"{_AXES[i]}")
    _shade_pushes(axes[2], pushes)
    axes[2].set_ylabel("CoM - reference [mm]")
    axes[2].grid(alpha=0.3)
    axes[2].legend(loc="best", fontsize=8)
    for i, ax in enumerate(axes[:2]):
        ax.plot(t, data["com_ref"][:, i], "k--", lw=1.2, label="reference")
        ax.plot(t, data["com"][:, i], "tab:blue", lw=1.0, label="plant CoM")
        if np.any(np.isfinite(data["com_wholebody"][:, i])):
            ax.plot(
                t, data["com_wholebody"][:, i], "tab:green", lw=0.8, ls=":", label="whole-body CoM"
            )
        _shade_pushes(ax, pushes)
        ax.set_ylabel(f"CoM {_AXES[i]} [m]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"{title}: CoM against the reference")
    paths.append(_save(fig, out_dir / "com.png", plt))

    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for i, ax in enumerate(axes):
        _shade_supports(ax, supports, i, float(t[-1]))
        ax.plot(t, data["zmp_ref"][:, i], "k--", lw=1.0, label="planned ZMP")
        ax.plot(t, data["zmp_cmd"][:, i], "tab:orange", lw=0.6, alpha=0.7, label="commanded ZMP")
        ax.plot(t, data["zmp"][:, i], "tab:blue", lw=1.0, label="applied ZMP")
        _shade_pushes(ax, pushes)
        ax.set_ylabel(f"ZMP {_AXES[i]} [m]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"{title}: ZMP against the support polygon (extent per axis)")
    paths.append(_save(fig, out_dir / "zmp.png", plt))

    extent = _top_view_extent(geometry, data["com"], adjusted)
    fig, ax = plt.subplots(figsize=_top_view_size(extent))
    _draw_footsteps(ax, geometry, adjusted)
    ax.plot(data["zmp_ref"][:, 0], data["zmp_ref"][:, 1], "k--", lw=0.8, label="planned ZMP")
    ax.plot(data["zmp"][:, 0], data["zmp"][:, 1], "tab:orange", lw=1.0, label="applied ZMP")
    ax.plot(data["com_ref"][:, 0], data["com_ref"][:, 1], "k:", lw=1.0, label="CoM reference")
    ax.plot(data["com"][:, 0], data["com"][:, 1], "tab:green", lw=1.2, label="CoM")
    if extent is not None:  # the feet and the CoM; a fallen robot's ZMP leaves the view
        ax.set_xlim(*extent[:, 0])
        ax.set_ylim(*extent[:, 1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(
        f"{title}: top view (footsteps: blue left, red right"
        + (f"; {len(adjusted)} footstep(s) adjusted)" if adjusted else ")")
    )
    paths.append(_save(fig, out_dir / "zmp_top.png", plt))

    switches = _contact_switches(data)
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for i, ax in enumerate(axes):
        for k, ts in enumerate(switches):
            ax.axvline(
                ts,
                color="tab:gray",
                lw=0.5,
                alpha=0.5,
                label="foot contact switch" if k == 0 else None,
            )
        ax.plot(t, data["d"][:, i], "k", lw=1.2, label="d (true push F/m)")
        ax.plot(t, data["d_hat"][:, i], "tab:blue", lw=1.0, label="d_hat (UDE)")
        _shade_pushes(ax, pushes)
        ax.set_ylabel(f"d {_AXES[i]} [m/s^2]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(
        f"{title}: disturbance and its estimate\n(spikes at touchdowns: the impact steps the "
        "measured CoM velocity, which the UDE differences; the LIPM has no impacts)",
        fontsize=10,
    )
    paths.append(_save(fig, out_dir / "disturbance.png", plt))

    xi = capture_point(t, data["com"])
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for i, ax in enumerate(axes):
        _shade_supports(ax, supports, i, float(t[-1]))
        ax.plot(t, data["com"][:, i], "tab:orange", lw=0.8, alpha=0.8, label="CoM")
        ax.plot(t, xi[:, i], "tab:purple", lw=1.0, label="capture point c + v / omega")
        _shade_pushes(ax, pushes)
        ax.set_ylabel(f"{_AXES[i]} [m]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    which = "the support followed (the plan's, the run's after a recovery step)"
    fig.suptitle(
        f"{title}: capture point against "
        + (which if adjusted else "the planned support")
        + " (extent per axis)"
    )
    paths.append(_save(fig, out_dir / "capture_point.png", plt))

    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(t, data["com_ref"][:, 2], "k--", lw=1.0, label="reference CoM z")
    ax.plot(t, data["com"][:, 2], "tab:blue", lw=1.0, label="CoM z")
    if np.any(data["base_height"]):
        ax.plot(t, data["base_height"], "tab:green", lw=1.0, label="base height")
    _shade_pushes(ax, pushes)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("height [m]")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.suptitle(f"{title}: CoM and base height")
    paths.append(_save(fig, out_dir / "com_height.png", plt))

    q = data["q"]
    if q.ndim == 2 and q.shape[1] > 7:
        fig, ax = plt.subplots(figsize=(9, 4))
        rpy = _roll_pitch_yaw(q[:, 3:7])
        for k, name in enumerate(("roll", "pitch", "yaw")):
            ax.plot(t, rpy[:, k], lw=1.0, label=f"base {name}")
        ax.plot(t, data["base_tilt"], "k:", lw=1.0, label="base tilt (z axis to vertical)")
        _shade_pushes(ax, pushes)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("[rad]")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
        fig.suptitle(f"{title}: base orientation (roll, pitch, yaw about fixed x, y, z)")
        paths.append(_save(fig, out_dir / "base_orientation.png", plt))
        if "joint_position_limits" in data:
            paths.append(_joints_plot(out_dir, data, pushes, title, plt))
    return paths


_SIDE_COLORS = {"left": "tab:blue", "right": "tab:red"}


#: Margin of the top view around the footsteps and the CoM path [m].
TOP_VIEW_MARGIN = 0.1


def _top_view_extent(
    geometry: WalkGeometry, com: NDArray[np.float64], adjusted: Sequence[AdjustedFootstep]
) -> NDArray[np.float64] | None:
    """``[[x_min, y_min], [x_max, y_max]]`` [m] of the footsteps (plan and adjusted) and
    the CoM path, ``TOP_VIEW_MARGIN`` around; None without a finite point."""
    points = [com[:, :2]] + [f.corners for f in geometry.footsteps]
    points += [s.corners_adjusted for s in adjusted]
    xy = np.vstack([p for p in points if len(p)])
    finite = xy[np.all(np.isfinite(xy), axis=1)]
    if len(finite) == 0:
        return None
    return np.array([finite.min(axis=0) - TOP_VIEW_MARGIN, finite.max(axis=0) + TOP_VIEW_MARGIN])


def _top_view_size(extent: NDArray[np.float64] | None) -> tuple[float, float]:
    """Figure size [in] of the top view of ``extent`` with equal axes."""
    if extent is None:
        return 10.0, 5.0
    width, height = extent[1] - extent[0]
    ratio = float(width / height)
    if ratio >= 1.6:
        return 10.0, max(3.5, 10.0 / ratio + 1.2)
    return max(5.5, 7.0 * ratio + 2.5), 7.5


def _draw_footsteps(ax: Any, geometry: WalkGeometry, adjusted: Sequence[AdjustedFootstep]) -> None:
    """The plan's footsteps, each with its own yaw, numbered; those the walk left
    after a recovery step dashed; each recovery step filled with an orange edge,
    an arrow from the footstep it replaced."""
    left = abandoned_footsteps(adjusted, len(geometry.footsteps))
    labelled: set[str] = set()
    for k, footstep in enumerate(geometry.footsteps):
        closed = np.vstack([footstep.corners, footstep.corners[:1]])
        color = _SIDE_COLORS.get(footstep.side, "tab:green")
        if k in left:
            label = None if "not walked" in labelled else "planned, not walked (recovery)"
            labelled.add("not walked")
            ax.plot(
                closed[:, 0], closed[:, 1], color=color, lw=0.9, ls="--", alpha=0.7, label=label
            )
        else:
            label = None if footstep.side in labelled else f"{footstep.side} footstep"
            labelled.add(footstep.side)
            ax.fill(closed[:, 0], closed[:, 1], color=color, alpha=0.15, label=label)
            ax.plot(closed[:, 0], closed[:, 1], color=color, lw=0.8)
        ax.text(*footstep.p_world_sole[:2], str(k), fontsize=7, ha="center", va="center")
    for i, step in enumerate(adjusted):
        closed = np.vstack([step.corners_adjusted, step.corners_adjusted[:1]])
        ax.fill(
            closed[:, 0],
            closed[:, 1],
            facecolor=_SIDE_COLORS.get(step.side, "tab:green"),
            alpha=0.45,
            edgecolor="none",
        )
        ax.plot(
            closed[:, 0],
            closed[:, 1],
            color="tab:orange",
            lw=1.8,
            label="adjusted footstep (recovery step)" if i == 0 else None,
        )
        start, end = step.T_world_nominal[:2, 3], step.T_world_adjusted[:2, 3]
        if step.shift_m > 1e-3:
            ax.annotate(
                "",
                xy=tuple(end),
                xytext=tuple(start),
                arrowprops={"arrowstyle": "->", "color": "tab:orange", "lw": 1.0},
            )
        ax.text(*end, f"R{i + 1}", fontsize=7, ha="center", va="center", fontweight="bold")


#: Number of joints shown against their position limits (those closest to them).
JOINT_PLOT_JOINTS = 6


def _roll_pitch_yaw(quaternions_xyzw: NDArray[np.float64]) -> NDArray[np.float64]:
    """Roll, pitch, yaw [rad] (R = Rz(yaw) Ry(pitch) Rx(roll)) of (n, 4) (x, y, z, w)."""
    x, y, z, w = quaternions_xyzw.T
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], axis=1)


def _joints_plot(
    out_dir: Path, data: dict[str, NDArray[Any]], pushes: Sequence[Push], title: str, plt: Any
) -> Path:
    """Joint positions as a fraction of their range (0: lower, 1: upper limit)."""
    t = data["t"]
    lower, upper = data["joint_position_limits"]
    joints = data["q"][:, 7:]
    names = [str(n) for n in data.get("joint_names", ())]
    span = np.where(upper > lower, upper - lower, np.nan)
    fraction = (joints - lower) / span
    closeness = np.nanmax(np.abs(fraction - 0.5), axis=0)  # 0.5: at a limit
    worst = [j for j in np.argsort(np.nan_to_num(closeness))[::-1] if np.isfinite(span[j])]
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for j in worst[:JOINT_PLOT_JOINTS]:
        ax.plot(t, fraction[:, j], lw=0.9, label=names[j] if j < len(names) else f"joint {j}")
    ax.axhline(0.0, color="k", ls="--", lw=1.0, label="position limits")
    ax.axhline(1.0, color="k", ls="--", lw=1.0)
    _shade_pushes(ax, pushes)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("(q - q_min) / (q_max - q_min)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=7)
    n = min(JOINT_PLOT_JOINTS, len(worst))
    fig.suptitle(f"{title}: joints against their position limits ({n} closest)")
    return _save(fig, out_dir / "joints.png", plt)


#: Share of the run's peak normal force below which a foot's CoP is not drawn.
COP_MIN_LOAD = 0.05

#: Number of joints shown in the torque figure (those closest to their limits).
TORQUE_PLOT_JOINTS = 6


def write_dynamics_plots(
    out_dir: Path,
    data: dict[str, NDArray[Any]],
    joint_names: Sequence[str],
    pushes: Sequence[Push],
    title: str,
) -> list[Path]:
    """Write ``contact_forces.png``, ``cop.png`` and ``torques.png``.

    Args:
        out_dir: Output folder.
        data: The recorded arrays, with those of
            :meth:`~udewalk.runner.Recorder.arrays` (with the constants the walk adds).
        joint_names: Names of the actuated joints (order of ``data["tau"]``).
        pushes: The pushes of the run (shaded).
        title: Figure title prefix.

    Returns:
        The files written.
    """
    plt = _pyplot()
    out_dir.mkdir(parents=True, exist_ok=True)
    t = data["t"][: len(data["tau"])]
    feet = [str(f) for f in data["feet"]]
    mu = float(data["friction"])
    paths: list[Path] = []

    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for i, ax in enumerate(axes):
        force = np.where(data["touching"][:, i : i + 1], data["contact_force"][:, i], np.nan)
        f_t = np.linalg.norm(force[:, :2], axis=1)
        # The cone bound is a wide pale band under the lines: with mu = 1 it is f_z.
        ax.plot(
            t,
            mu * force[:, 2],
            color="tab:gray",
            lw=4.0,
            alpha=0.35,
            label=f"cone bound mu f_z (mu = {mu:g})",
        )
        ax.plot(t, force[:, 2], "tab:blue", lw=1.0, label="normal f_z")
        ax.plot(t, f_t, "tab:orange", lw=1.0, label="tangential |f_t|")
        _shade_pushes(ax, pushes)
        ax.set_ylabel(f"{feet[i]} foot [N]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"{title}: measured contact force per foot (MuJoCo)")
    paths.append(_save(fig, out_dir / "contact_forces.png", plt))

    # [foot, axis, (min, max)]; runs saved before per-foot rectangles have one for both
    per_foot = data.get("sole_bounds_per_foot", np.stack([data["sole_bounds"]] * 2))
    cop = loaded_cop(data["contact_force"], data["cop_in_sole"])
    fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True, sharey="row")
    for row, axis in enumerate(_AXES):
        for col, foot in enumerate(feet):
            ax = axes[row, col]
            ax.plot(t, 1e3 * cop[:, col, row], "tab:blue", lw=1.0, label="CoP")
            for k, bound in enumerate(per_foot[col][row]):
                ax.axhline(
                    1e3 * bound, color="k", ls="--", lw=0.8, label="sole edge" if k == 0 else None
                )
            _shade_pushes(ax, pushes)
            ax.grid(alpha=0.3)
            if row == 0:
                ax.set_title(f"{foot} foot", fontsize=10)
            if col == 0:
                ax.set_ylabel(f"CoP {axis} in sole [mm]")
    axes[0, 0].legend(loc="best", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(
        f"{title}: CoP of each loaded foot against its sole rectangle (sole frame; "
        f"f_z >= {100 * COP_MIN_LOAD:g} % of the peak)"
    )
    paths.append(_save(fig, out_dir / "cop.png", plt))

    ratio = np.abs(data["tau"]) / data["tau_limit"]
    peak = ratio.max(axis=0) if len(ratio) else np.zeros(ratio.shape[1])
    worst = np.argsort(peak)[::-1][:TORQUE_PLOT_JOINTS]
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for j in worst:
        ax.plot(t, ratio[:, j], lw=0.9, label=f"{joint_names[j]} (max {peak[j]:.2f})")
    ax.axhline(1.0, color="k", ls="--", lw=1.0, label="effort limit")
    _shade_pushes(ax, pushes)
    ax.set_ylim(0.0, max(1.1, float(peak.max(initial=0.0)) * 1.05))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|tau| / tau_max")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=7)
    fig.suptitle(f"{title}: joint torques against their limits ({len(worst)} closest)")
    paths.append(_save(fig, out_dir / "torques.png", plt))
    return paths


def loaded_cop(
    contact_force: NDArray[np.float64], cop_in_sole: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Each foot's CoP (n, 2, 2) [m], NaN while its normal force is under
    ``COP_MIN_LOAD`` of the run's peak (and under 1 N).

    The CoP of an almost unloaded foot (lift-off, touchdown) is a ratio of two small
    numbers that jumps to the sole edge; it says nothing about balance.
    """
    f_z = np.nan_to_num(contact_force[:, :, 2])
    threshold = max(COP_MIN_LOAD * float(f_z.max(initial=0.0)), 1.0)
    return np.where((f_z >= threshold)[:, :, None], cop_in_sole, np.nan)


def _save(fig: Any, path: Path, plt: Any) -> Path:
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return path


def write_stepping_plot(
    out: Path,
    data: dict[str, NDArray[Any]],
    nominal: WalkReference,
    stepping: dict[str, Any],
    title: str,
    followed: WalkReference | None = None,
) -> Path:
    """``stepping.png``: footsteps from above, nominal (gray), adjusted as first
    planned (orange, dashed) and as last retargeted (orange), landed (measured,
    green), the capture point's path, and the support it ends in (the followed
    reference's last polygon, the capture point's region).

    Args:
        out: Folder.
        data: The recorded arrays (``t``, ``com``).
        nominal: The nominal plan (its footsteps).
        stepping: :func:`~udewalk.walking.stepping.stepping_summary` of the run.
        title: Figure title.
        followed: The reference followed at the end (a recovery step's).
    """
    from udewalk.planning.support_polygon import foot_rectangle

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 6))
    length, width = nominal.foot_length, nominal.foot_width

    def sole(xy: Any, yaw_T: NDArray[np.float64] | None = None) -> NDArray[Any]:
        T = np.eye(4) if yaw_T is None else np.array(yaw_T, dtype=float)
        T[:2, 3] = xy
        corners = foot_rectangle(T, length, width)
        return np.vstack([corners, corners[:1]])

    for i, f in enumerate(nominal.footstep_plan.footsteps):
        c = sole(f.p_world_sole[:2], f.T_world_sole)
        ax.plot(c[:, 0], c[:, 1], color="tab:gray", lw=1, label="nominal" if i == 0 else None)
    for i, step in enumerate(stepping.get("steps", [])):
        first = sole(step["first_planned"])
        ax.plot(
            first[:, 0],
            first[:, 1],
            "--",
            color="tab:orange",
            lw=1,
            label="adjusted (first plan)" if i == 0 else None,
        )
        last = sole(step["planned"])
        ax.plot(
            last[:, 0],
            last[:, 1],
            color="tab:orange",
            lw=1.5,
            label="adjusted (last plan)" if i == 0 else None,
        )
        if step.get("landed") is not None:
            landed = sole(step["landed"])
            ax.plot(
                landed[:, 0],
                landed[:, 1],
                color="tab:green",
                lw=2,
                label="landed (measured)" if i == 0 else None,
            )
    if len(data["t"]) >= 2:
        xi = capture_point(data["t"], data["com"], ground_height=0.0)
        ax.plot(xi[:, 0], xi[:, 1], color="tab:blue", lw=1, label="capture point")
    if followed is not None:
        region = followed.phases[-1].polygon.vertices
        closed = np.vstack([region, region[:1]])
        ax.fill(closed[:, 0], closed[:, 1], color="tab:green", alpha=0.15, label="final support")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{title}: {stepping.get('steps_taken', 0)} recovery step(s)")
    ax.legend(loc="best", fontsize=8)
    return _save(fig, out / "stepping.png", plt)
