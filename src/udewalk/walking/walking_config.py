"""How a :class:`~udewalk.walking.WalkingController` walks (or stands)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from udewalk._validation import finite, positive
from udewalk.control import CONTROLLER_KINDS
from udewalk.errors import InvalidParameterError
from udewalk.planning.footsteps import FOOTSTEP_PLANNERS
from udewalk.planning.gait import GaitParameters
from udewalk.planning.steering import CommandSchedule, GaitTable, VelocityCommand
from udewalk.planning.step_adjuster import StepAdjusterConfig
from udewalk.wholebody.id import InverseDynamicsGains
from udewalk.wholebody.ik import IkSettings

#: ``"dynamics"``: inverse dynamics, joint torques (a torque-controlled robot or
#: MuJoCo); ``"kinematic"``: inverse kinematics, joint positions.
WholeBodyMode = Literal["dynamics", "kinematic"]
WHOLE_BODY_MODES: tuple[str, ...] = ("dynamics", "kinematic")

#: Whole-body gains of a walk: the defaults, the torso held four times stiffer
#: (closed-loop natural frequency 20 rad/s instead of 10) so that the momentum the
#: QP borrows from it in each single support does not accumulate over the steps
#: (see ``InverseDynamicsGains.torso_posture_kp``). With the standing default,
#: G1's waist roll runs into its limit within three 0.2 m steps.
WALKING_GAINS = InverseDynamicsGains(torso_posture_kp=400.0)


@dataclass(frozen=True)
class WalkingConfig:
    """Reference, CoM loop and whole-body layer of a walking controller.

    ``steps == 0`` is standing: the reference holds the CoM, soles and trunk
    where :meth:`WalkingController.reset` found them (a plan of zero steps).

    Attributes:
        controller: CoM loop, ``"ude-sfc"`` or ``"sfc"``.
        mode: Whole-body layer, ``"dynamics"`` (torques) or ``"kinematic"``
            (joint positions).
        steps: Number of steps (0: stand).
        step_length: Forward offset between successive footsteps [m]
            (required when walking without a ``command``).
        command: A velocity command or a schedule of them: the footsteps follow
            it (:func:`~udewalk.planning.steering.footsteps_from_command`, clamped
            to the gait's step limits) instead of ``step_length``.
        max_speed: Fastest planar speed ``|(vx, vy)|`` measured feasible for the
            gait [m/s] (the spec's fastest ``walking.gait_by_speed`` row); None: no
            bound (:class:`~udewalk.planning.steering.StepLimits`).
        clamp_speed: A faster command is scaled down to ``max_speed``; False: it
            is walked as asked with a warning (the walk overrides the gait timing).
        gaits: Gait timing per commanded speed (the spec's ``walking.gait_by_speed``
            rows at the walk's CoM height,
            :class:`~udewalk.planning.steering.GaitTable`): each step of a command
            walk takes its command's row (single/double support, swing height);
            None: every step ``gait``'s.
        gait: Gait timing, feet and CoM height of the plan (required when walking).
        footstep_planner: ``"repetitive"`` or ``"naive"``.
        settling_time: 2 % settling time of the CoM tracking error [s].
        damping_ratio: Damping ratio of the tracking error.
        filter_time_constant: UDE filter time constant ``tau`` [s].
        com_height: CoM height of the CoM loop's LIPM [m]; None: the gait's
            when walking, the robot's (spec posture) when standing.
        dt: Control period [s].
        anti_windup: Report the whole-body layer's achieved CoM acceleration to
            the CoM loop (False only to show the wind-up).
        gains: Inverse-dynamics gains; None: :data:`WALKING_GAINS` when
            walking, the defaults when standing.
        ik: Inverse-kinematics settings (kinematic mode and the start pose of
            a walk); None: the defaults at ``dt``.
        stepping: Reactive stepping (:mod:`udewalk.walking.stepping`): adjust the
            next footstep and its timing when the capture point runs away, and
            step when standing.
        step_adjuster: Settings of the step adjustment (``use_d_hat``, reach,
            timing); None: the robot's (:meth:`StepAdjusterConfig.for_robot`).
    """

    controller: str = "ude-sfc"
    mode: str = "dynamics"
    steps: int = 0
    step_length: float | None = None
    command: VelocityCommand | CommandSchedule | None = None
    max_speed: float | None = None
    clamp_speed: bool = True
    gaits: GaitTable | None = None
    gait: GaitParameters | None = None
    footstep_planner: str = "repetitive"
    settling_time: float = 0.5
    damping_ratio: float = 1.0
    filter_time_constant: float = 0.005
    com_height: float | None = None
    dt: float = 1e-3
    anti_windup: bool = True
    gains: InverseDynamicsGains | None = None
    ik: IkSettings | None = None
    stepping: bool = True
    step_adjuster: StepAdjusterConfig | None = None

    def __post_init__(self) -> None:
        if self.controller not in CONTROLLER_KINDS:
            raise InvalidParameterError(
                "controller", self.controller, f"must be one of {list(CONTROLLER_KINDS)}"
            )
        if self.mode not in WHOLE_BODY_MODES:
            raise InvalidParameterError("mode", self.mode, f"must be one of {WHOLE_BODY_MODES}")
        if isinstance(self.steps, bool) or not isinstance(self.steps, int) or self.steps < 0:
            raise InvalidParameterError("steps", self.steps, "must be an integer >= 0")
        if self.steps > 0:
            if self.gait is None:
                raise InvalidParameterError("gait", None, "a walk (steps > 0) needs its gait")
            if self.step_length is None and self.command is None:
                raise InvalidParameterError(
                    "step_length", None, "a walk (steps > 0) needs its step length or a command"
                )
        if self.command is not None:
            object.__setattr__(self, "command", CommandSchedule.of(self.command))
        if self.step_length is not None:
            length = finite("step_length", self.step_length)
            if length < 0.0:
                raise InvalidParameterError("step_length", self.step_length, "must be >= 0")
            object.__setattr__(self, "step_length", length)
        if self.footstep_planner not in FOOTSTEP_PLANNERS:
            raise InvalidParameterError(
                "footstep_planner", self.footstep_planner, f"must be one of {FOOTSTEP_PLANNERS}"
            )
        for name in ("settling_time", "damping_ratio", "filter_time_constant", "dt"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        if self.com_height is not None:
            object.__setattr__(self, "com_height", positive("com_height", self.com_height))
        if self.max_speed is not None:
            object.__setattr__(self, "max_speed", positive("max_speed", self.max_speed))
        if self.gaits is not None and not isinstance(self.gaits, GaitTable):
            raise InvalidParameterError("gaits", self.gaits, "must be a GaitTable")

    @property
    def walking(self) -> bool:
        """Whether the plan has steps."""
        return self.steps > 0

    def whole_body_gains(self) -> InverseDynamicsGains:
        """The inverse-dynamics gains this configuration uses."""
        if self.gains is not None:
            return self.gains
        return WALKING_GAINS if self.walking else InverseDynamicsGains()

    def ik_settings(self) -> IkSettings:
        """The inverse-kinematics settings this configuration uses."""
        return self.ik if self.ik is not None else IkSettings(dt=self.dt)
