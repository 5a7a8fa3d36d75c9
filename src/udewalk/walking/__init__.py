"""The online walking controller: measured ``(q, v)`` in, joint command out.

Data path: :mod:`udewalk.model` -> :mod:`udewalk.control` (CoM loop) ->
:mod:`udewalk.planning` (footsteps, CoM/ZMP plan) -> :mod:`udewalk.wholebody`
(inverse dynamics / kinematics) -> **walking** -> :mod:`udewalk.plants` ->
:mod:`udewalk.runner` (the loop) -> :mod:`udewalk.experiments` -> CLI.

Public API:

- :class:`WalkingController`: built from a :class:`~udewalk.robots.Robot` and a
  :class:`WalkingConfig`; ``reset(q, v)``; ``step(t, q, v) -> JointCommand``;
  ``status`` (internals for logging); ``replan(reference)``.
- :class:`WalkingConfig`: CoM loop, whole-body mode (``"dynamics"`` torques or
  ``"kinematic"`` positions), steps (0 = standing), gait, gains.
- :class:`JointCommand`: ``tau``; desired ``q``, ``v``, ``a``; the ZMP of the
  commanded motion; ``ok`` / ``failure`` / ``message``.
- :class:`WalkingStatus`: d_hat, planned phase and support, commanded and
  achieved CoM acceleration and ZMP, QP status.
- :class:`StandingReference`: the plan of zero steps.
"""

from udewalk.walking.joint_command import JointCommand
from udewalk.walking.standing_reference import StandingReference
from udewalk.walking.walking_config import (
    WALKING_GAINS,
    WHOLE_BODY_MODES,
    WalkingConfig,
    WholeBodyMode,
)
from udewalk.walking.walking_controller import WalkingController
from udewalk.walking.walking_status import WalkingStatus

__all__ = [
    "WALKING_GAINS",
    "WHOLE_BODY_MODES",
    "JointCommand",
    "StandingReference",
    "WalkingConfig",
    "WalkingController",
    "WalkingStatus",
    "WholeBodyMode",
]
