"""Figures 3, 4 and 5 of the paper, drawn from a :class:`PaperResult`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from udewalk.experiments.paper import PaperResult
from udewalk.io import atomic_path

_LABELS = {"sfc": "SFC", "ude_sfc": "UDE+SFC"}


def write_paper_figures(result: PaperResult, out_dir: Path) -> list[Path]:
    """Write ``fig3_trajectory.png``, ``fig4_position.png``, ``fig5_disturbance.png``.

    Args:
        result: Output of :func:`udewalk.experiments.paper.reproduce`.
        out_dir: Folder, created if missing.

    Returns:
        The paths written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    runs = result.exact
    tag = f"reading '{result.reading.name}'"
    paths = []

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), constrained_layout=True)
    for ax, design, letter in zip(axes, ("sfc", "ude_sfc"), "ab", strict=True):
        x, y = runs[design]["x"], runs[design]["y"]
        ax.plot(x.x_ref, y.x_ref, "k--", lw=2, label="reference (natural response)")
        ax.plot(x.x, y.x, "C0" if design == "sfc" else "C2", lw=1.2, label=_LABELS[design])
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(f"({letter}) {_LABELS[design]}")
        ax.legend(loc="best", fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle(f"Fig. 3: CoM trajectory tracking of the 3D-LIP ({tag})")
    paths.append(out_dir / "fig3_trajectory.png")
    with atomic_path(paths[-1]) as tmp:
        fig.savefig(tmp, dpi=120)
    plt.close(fig)

    def position(ax: Any, axis: str) -> str:
        ref = runs["sfc"][axis]
        ax.plot(ref.t, ref.x_ref, "k--", lw=2, label=f"{axis}* reference")
        ax.plot(ref.t, runs["sfc"][axis].x, "C0", label="SFC")
        ax.plot(ref.t, runs["ude_sfc"][axis].x, "C2", label="UDE+SFC")
        ax.set_ylabel(f"{axis} [m]")
        return f"{axis} plane"

    def disturbance(ax: Any, axis: str) -> str:
        run = runs["ude_sfc"][axis]
        ax.plot(run.t, run.d, "k", lw=2, label=f"d_{axis}")
        ax.plot(run.t, run.d_hat, "C3--", label=f"d_{axis} estimate (UDE)")
        ax.set_ylabel(f"d_{axis} [m/s^2]")
        return f"d_{axis} and its estimate"

    for draw, name, suptitle in (
        (position, "fig4_position.png", "Fig. 4: tracking of the walking primitive"),
        (disturbance, "fig5_disturbance.png", "Fig. 5: disturbance estimation of the UDE+SFC"),
    ):
        fig, axes = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True, constrained_layout=True)
        for ax, axis, letter in zip(axes, ("x", "y"), "ab", strict=True):
            ax.set_title(f"({letter}) {draw(ax, axis)}")
            ax.legend(loc="best", fontsize=8)
            ax.grid(alpha=0.3)
        axes[-1].set_xlabel("t [s]")
        fig.suptitle(f"{suptitle} ({tag})")
        paths.append(out_dir / name)
        with atomic_path(paths[-1]) as tmp:
            fig.savefig(tmp, dpi=120)
        plt.close(fig)
    return paths
