"""Experiments: scenarios composed of the walking controller, a plant and the run loop.

- :mod:`~udewalk.experiments.walk` (``udewalk walk``): :class:`WalkConfig`,
  :func:`prepare_walk`, :func:`run_walk` -> :class:`WalkResult`;
- :mod:`~udewalk.experiments.push` (``udewalk push``): :class:`PushSetup`,
  :func:`run_push` -> :class:`PushResult`;
- :mod:`~udewalk.experiments.push_search` (``udewalk push --find-max``):
  :func:`find_max_push_grid` -> :class:`PushGridResult`;
- :mod:`~udewalk.experiments.paper` (``udewalk paper``): the paper's
  simulations, :func:`reproduce`;
- :mod:`~udewalk.experiments.walk_tuning`: per-robot gait and gains,
  :func:`default_tuning`.

Names are imported on first use (the CLI starts without loading MuJoCo).
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "WalkConfig": "walk",
    "WalkResult": "walk",
    "prepare_walk": "walk",
    "run_walk": "walk",
    "PushSetup": "push",
    "PushResult": "push",
    "run_push": "push",
    "find_max_push_grid": "push_search",
    "PushGridResult": "push_search",
    "reproduce": "paper",
    "WalkTuning": "walk_tuning",
    "default_tuning": "walk_tuning",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'udewalk.experiments' has no attribute {name!r}")
    return getattr(importlib.import_module(f"udewalk.experiments.{module}"), name)
