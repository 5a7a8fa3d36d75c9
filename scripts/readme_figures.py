"""The README's pictures: a frame of a walk's replay.html and one of its plots.

Usage: ``python scripts/readme_figures.py [--out docs/img]`` (``make figures``). Walks
Talos six steps on the LIPM plant, pushed sideways, then opens its ``replay.html`` in
headless Chromium (Debian's ``chromium``, driven by Playwright; PLATFORM.md's flags),
waits for the player to start (it waits for the meshes), pauses at the push and saves
the page as ``replay.png``; copies ``capture_point.png`` beside it.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

from udewalk.cli import main as udewalk
from udewalk.viewers import HEADLESS_CHROMIUM_FLAGS

CHROMIUM_FLAGS = list(HEADLESS_CHROMIUM_FLAGS)
PUSH = "t=3.6,fx=0,fy=40,duration=0.2"  # in the second single support
T_FRAME = 3.7  # [s] the replay frame shown: the push acts
TIMEOUT_MS = 120_000


def screenshot(html: Path, png: Path, t: float, size: tuple[int, int] = (820, 520)) -> None:
    """Save the replay page paused at ``t`` [s] (overlay and controls included)."""
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium")
    if chromium is None:
        raise SystemExit("needs chromium (make system-deps)")
    with sync_playwright() as p, tempfile.TemporaryDirectory() as profile:
        context = p.chromium.launch_persistent_context(
            profile,
            executable_path=chromium,
            headless=True,
            args=CHROMIUM_FLAGS,
            viewport={"width": size[0], "height": size[1]},
        )
        try:
            page = context.new_page()
            page.goto(html.resolve().as_uri(), wait_until="load", timeout=TIMEOUT_MS)
            page.wait_for_function(
                "() => typeof udewalk_player !== 'undefined' && udewalk_player.started",
                polling=250,
                timeout=TIMEOUT_MS,
            )
            page.evaluate(
                """(t) => {
                  udewalk_player.pause();
                  udewalk_player.seek(t);
                  const c = viewer.scene_tree.find(["meshcat", "com", "current"]).object.position;
                  udewalk_set_camera([c.x, c.y, 0.6], [c.x + 1.5, c.y + 1.25, 1.05]);
                  // meshcat's own menu (dat.gui): the page's controls are at the bottom
                  document.querySelectorAll(".dg").forEach((e) => { e.style.display = "none"; });
                }""",
                t,
            )
            page.wait_for_timeout(1000)  # a few frames drawn at the new pose
            page.screenshot(path=str(png))
        finally:
            context.close()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/img"), help="(default: docs/img)")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "walk"
        status = udewalk(
            ["walk", "--robot", "talos", "--steps", "6", "--push", PUSH, "--out", str(run)]
        )
        if status != 0:
            print(f"the walk ended with status {status}", file=sys.stderr)
            return status
        screenshot(run / "replay.html", args.out / "replay.png", T_FRAME)
        shutil.copyfile(run / "capture_point.png", args.out / "capture_point.png")
    for name in ("replay.png", "capture_point.png"):
        path = args.out / name
        print(f"{path} ({path.stat().st_size / 1e3:.0f} kB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
