"""Viewers: a self-contained meshcat replay file and a live meshcat view.

meshcat is imported only when a viewer is built or a replay is written, so importing
this package costs nothing for runs without ``--meshcat``.
"""

from udewalk.viewers.base import Viewer
from udewalk.viewers.headless import HEADLESS_CHROMIUM_FLAGS
from udewalk.viewers.live import LiveViewer
from udewalk.viewers.replay import (
    DEFAULT_FPS,
    PushMarker,
    ReplayFile,
    ReplayPhase,
    ReplayRecorder,
    ReplayStep,
    write_replay_html,
)

__all__ = [
    "DEFAULT_FPS",
    "HEADLESS_CHROMIUM_FLAGS",
    "LiveViewer",
    "PushMarker",
    "ReplayFile",
    "ReplayPhase",
    "ReplayRecorder",
    "ReplayStep",
    "Viewer",
    "write_replay_html",
]
