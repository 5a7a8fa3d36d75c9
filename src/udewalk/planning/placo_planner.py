"""Footsteps and the CoM/ZMP reference from PlaCo's planners and walk pattern generator."""

from __future__ import annotations

import bisect
import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from udewalk._validation import finite_array, positive
from udewalk.errors import InvalidParameterError, PlanningError
from udewalk.planning.base import ReferenceSample, Stance, SupportPhase, WalkReference
from udewalk.planning.dynamics_filter import (
    CorrectedWalkReference,
    DynamicsFilterResult,
    DynamicsFilterSettings,
    WholeBodyPass,
    dynamics_filter,
)
from udewalk.planning.footsteps import Footstep, FootstepPlan, Side, plan_footsteps, to_footsteps
from udewalk.planning.gait import GaitParameters
from udewalk.planning.steering import WalkTiming
from udewalk.planning.support_polygon import SupportPolygon
from udewalk.planning.zmp_check import DEFAULT_CHECK_DT, ZmpSupportCheck, require_zmp_in_support

if TYPE_CHECKING:
    import placo

#: Gravity used for the LIPM of the generator [m/s^2] (PlaCo's value).
GRAVITY = 9.81
#: The dynamics filter a planner runs unless told otherwise.
DEFAULT_DYNAMICS_FILTER = DynamicsFilterSettings()
#: Time over which a replanned walk fades out the old plan's dynamics-filter
#: correction [s] (a few pendulum time constants: its ZMP change stays small).
CORRECTION_FADE = 1.0
#: Steps each window of a walk keeps from its generator's plan.
WINDOW_STEPS = 4
#: Steps each window plans beyond the ones it keeps (the ZMP preview; it ends in a
#: double support without a terminal condition, replanned by the next window).
#: Four steps are many pendulum time constants: a preview of 3 moved the CoM
#: 1.3 um (Talos) to 11 um (G1) from the single QP's, 4 moves it 0.3-0.5 um.
PREVIEW_STEPS = 4
#: Relative difference below which a support's duration is its gait's default one
#: (PlaCo's ``double_support_duration()`` is a whole number of samples, ours a ratio
#: times the single support: they differ by rounding).
SAME_DURATION = 1e-9


class WindowedTrajectory:
    """PlaCo trajectories stitched at the starts of double supports.

    PlaCo's generator solves one jerk QP over the supports it is given, whose
    cost grows faster than their number (Talos: 20 steps in 1.0 s, 40 in 3.6-6.4 s,
    100 in 47 s and 2.6 GB; G1's finer samples: 10 steps in 8-19 s). A walk of
    more steps than one window is planned in windows instead: each plans
    :data:`WINDOW_STEPS` + :data:`PREVIEW_STEPS` steps and keeps the first
    :data:`WINDOW_STEPS`; the next one is replanned (``WalkPatternGenerator.replan``)
    from the CoM position, velocity and acceleration of the previous one at the
    start of a double support, where no foot swings. The cost is linear in the
    number of steps (windows of 4 + 4 plan G1's ten steps in half the time of 8
    + 4, and twice as fast as one QP); the CoM differs from the single QP's by
    0.3 um on Talos' 10 and 50 steps, 0.5 um on G1's 10, 7 um on the small
    humanoid's 30.

    Args:
        starts: Start time of each segment [s], increasing (the first is the walk's).
        trajectories: PlaCo's trajectory of each segment.
    """

    def __init__(self, starts: list[float], trajectories: list[placo.WPGTrajectory]) -> None:
        if not starts or len(starts) != len(trajectories):
            raise InvalidParameterError("starts", len(starts), "needs one start per trajectory")
        self.starts = list(starts)
        self.trajectories = list(trajectories)
        self.t_start = float(starts[0])
        self.t_end = float(trajectories[-1].t_end)

    def at(self, t: float) -> placo.WPGTrajectory:
        """The PlaCo trajectory that holds ``t`` [s]."""
        i = bisect.bisect_right(self.starts, t) - 1
        return self.trajectories[min(max(i, 0), len(self.trajectories) - 1)]

    def get_part_t_start(self, t: float) -> float:
        """Start of the support phase holding ``t`` [s]."""
        return float(self.at(t).get_part_t_start(t))

    def get_part_t_end(self, t: float) -> float:
        """End of the support phase holding ``t`` [s]."""
        return float(self.at(t).get_part_t_end(t))

    def get_support(self, t: float) -> placo.Support:
        """PlaCo's support holding ``t``."""
        return self.at(t).get_support(t)


class PlacoWalkReference(WalkReference):
    """A :class:`WalkReference` read from PlaCo's ``WPGTrajectory``.

    Args:
        trajectory: The generator's trajectory (a :class:`WindowedTrajectory` for a
            long walk; PlaCo's own for a walk planned in one window).
        gait: The gait it was planned with (foot size of the polygons).
        footstep_plan: Its footsteps.
        keep_alive: PlaCo objects the trajectory refers to (parameters, generator).
    """

    def __init__(
        self,
        trajectory: placo.WPGTrajectory | WindowedTrajectory,
        gait: GaitParameters,
        footstep_plan: FootstepPlan,
        keep_alive: tuple[object, ...] = (),
    ) -> None:
        self.trajectory = trajectory
        self.gait = gait
        self._keep_alive = keep_alive
        super().__init__(
            _phases_of(trajectory, gait),
            footstep_plan,
            omega=math.sqrt(GRAVITY / gait.com_height),
            sample_dt=gait.dt,
            foot_length=gait.foot_length,
            foot_width=gait.foot_width,
        )
        self.zmp_check: ZmpSupportCheck | None = None
        self.filter_result: DynamicsFilterResult | None = None
        self._inv_omega2 = 1.0 / (self.omega * self.omega)  # PlaCo's ZMP: c - c'' (1 / omega^2)
        self._grid = _sample_grid(self.phases, gait)

    def _clamp(self, t: float) -> float:
        return min(max(t, self.t_start), self.t_end - 1e-9)

    def trajectory_at(self, t: float) -> placo.WPGTrajectory:
        """PlaCo's trajectory holding ``t`` [s] (its window's, for a walk planned in
        windows), e.g. for PlaCo's ``WalkTasks.update_tasks_from_trajectory``."""
        trajectory = self.trajectory
        return trajectory.at(t) if isinstance(trajectory, WindowedTrajectory) else trajectory

    def com(self, t: float) -> NDArray[np.float64]:
        """CoM position [m], shape (3,)."""
        tc = self._clamp(t)
        return np.asarray(self.trajectory_at(tc).get_p_world_CoM(tc))

    def zmp(self, t: float) -> NDArray[np.float64]:
        """ZMP [m], shape (2,)."""
        tc = self._clamp(t)
        return np.asarray(self.trajectory_at(tc).get_p_world_ZMP(tc, self.omega))

    def zmps(self, t: ArrayLike) -> NDArray[np.float64]:
        """ZMP [m] at each time of ``t`` [s] (held at the ends), shape (n, 2).

        The generator's CoM jerk is constant over each of its samples (``sample_dt``
        from the start of each PlaCo trajectory; a support given its own duration,
        :class:`~udewalk.planning.steering.WalkTiming`, has its gait's number of
        samples over it, from its start), so the ZMP ``c - c'' / omega^2`` is
        a cubic there: it is evaluated from the CoM position, velocity,
        acceleration and jerk in the middle of each sample interval holding a
        time, four PlaCo calls per interval instead of one per time.
        """
        times = np.minimum(
            np.maximum(np.asarray(t, dtype=float).reshape(-1), self.t_start), self.t_end - 1e-9
        )
        if self._grid is not None:
            return self._zmps_on(times, *self._grid)
        out = np.empty((len(times), 2))
        trajectory = self.trajectory
        starts, segments = (
            (trajectory.starts, trajectory.trajectories)
            if isinstance(trajectory, WindowedTrajectory)
            else ([self.t_start], [trajectory])
        )
        segment = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(segments) - 1)
        h = self.sample_dt
        for i in np.unique(segment):
            rows = np.flatnonzero(segment == i)
            traj = segments[i]
            t0, t1 = float(traj.t_start), float(traj.t_end)
            interval, where = np.unique(np.floor((times[rows] - t0) / h), return_inverse=True)
            middles = np.minimum(t0 + (interval + 0.5) * h, 0.5 * (t0 + interval * h + t1))
            p, v, a, j = (
                np.array([get(float(m))[:2] for m in middles])
                for get in (
                    traj.get_p_world_CoM,
                    traj.get_v_world_CoM,
                    traj.get_a_world_CoM,
                    traj.get_j_world_CoM,
                )
            )
            tau = (times[rows] - middles[where])[:, None]
            p, v, a, j = p[where], v[where], a[where], j[where]
            com = p + tau * (v + tau * (a / 2.0 + tau * j / 6.0))
            out[rows] = com - (a + tau * j) / self.omega**2
        return out

    def _zmps_on(
        self, times: NDArray[np.float64], starts: NDArray[np.float64], dts: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """:meth:`zmps` at ``times`` (in the walk) on the samples of each phase
        (``starts``, ``dts``: each phase's start and sample period [s])."""
        ends = np.append(starts[1:], self.t_end)
        phase = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(starts) - 1)
        t0, h, t1 = starts[phase], dts[phase], ends[phase]
        interval = np.floor((times - t0) / h)
        middles = np.minimum(t0 + (interval + 0.5) * h, 0.5 * (t0 + interval * h + t1))
        unique, where = np.unique(middles, return_inverse=True)
        p, v, a, j = (np.empty((len(unique), 2)) for _ in range(4))
        for i, m in enumerate(unique):
            traj = self.trajectory_at(float(m))
            p[i] = traj.get_p_world_CoM(float(m))[:2]
            v[i] = traj.get_v_world_CoM(float(m))[:2]
            a[i] = traj.get_a_world_CoM(float(m))[:2]
            j[i] = traj.get_j_world_CoM(float(m))[:2]
        tau = (times - unique[where])[:, None]
        p, v, a, j = p[where], v[where], a[where], j[where]
        com = p + tau * (v + tau * (a / 2.0 + tau * j / 6.0))
        return np.asarray(com - (a + tau * j) / self.omega**2)

    def com_pieces(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The CoM as the generator made it: its jerk is constant over each of its
        samples (:meth:`zmps`), so over each it is the cubic of its position,
        velocity, acceleration and jerk at the sample's middle.

        Returns:
            The samples' starts [s], shape (n,), their middles [s], shape (n,), and
            the CoM's position, velocity, acceleration and jerk at the middles,
            shape (n, 4, 3).
        """
        if self._grid is not None:
            phase_starts, dts = self._grid
            segments = list(zip(phase_starts, [*phase_starts[1:], self.t_end], dts, strict=True))
        else:
            trajectory = self.trajectory
            starts = (
                trajectory.starts if isinstance(trajectory, WindowedTrajectory) else [self.t_start]
            )
            ends = [*starts[1:], self.t_end]
            segments = [(a, b, self.sample_dt) for a, b in zip(starts, ends, strict=True)]
        begins: list[float] = []
        middles: list[float] = []
        for t0, t1, h in segments:
            for i in range(math.ceil((t1 - t0) / h - 1e-9)):
                begins.append(t0 + i * h)
                middles.append(min(t0 + (i + 0.5) * h, 0.5 * (t0 + i * h + t1)))
        pvaj = np.empty((len(middles), 4, 3))
        for k, m in enumerate(middles):
            traj = self.trajectory_at(m)
            pvaj[k] = (
                traj.get_p_world_CoM(m),
                traj.get_v_world_CoM(m),
                traj.get_a_world_CoM(m),
                traj.get_j_world_CoM(m),
            )
        return np.array(begins), np.array(middles), pvaj

    def poses(self, times: ArrayLike) -> NDArray[np.float64]:
        """The left and right soles and the trunk at each of ``times`` [s] (held at
        the ends), shape (n, 41): each row the left sole's 4 x 4, the right's and
        the trunk's 3 x 3, raveled (row-major)."""
        times = np.asarray(times, dtype=float).reshape(-1)
        out = np.empty((len(times), 41))
        for k, t in enumerate(times):
            tc = self._clamp(float(t))
            traj = self.trajectory_at(tc)
            row = out[k]
            row[:16] = traj.get_T_world_left(tc).ravel()
            row[16:32] = traj.get_T_world_right(tc).ravel()
            row[32:] = traj.get_R_world_trunk(tc).ravel()
        return out

    def sample(self, t: float) -> ReferenceSample:
        """The reference at ``t`` [s] (held at the ends outside the walk)."""
        tc = self._clamp(t)
        traj = self.trajectory_at(tc)
        p = np.asarray(traj.get_p_world_CoM(tc))
        a = np.asarray(traj.get_a_world_CoM(tc))
        return ReferenceSample(
            t=t,
            p_world_com=p,
            v_world_com=np.asarray(traj.get_v_world_CoM(tc)),
            a_world_com=a,
            # PlaCo's get_p_world_ZMP(t, omega), bit for bit (it evaluates the CoM
            # and its acceleration again: half the cost of a sample).
            p_world_zmp=p[:2] - a[:2] * self._inv_omega2,
            T_world_left=np.asarray(traj.get_T_world_left(tc)),
            T_world_right=np.asarray(traj.get_T_world_right(tc)),
            R_world_trunk=np.asarray(traj.get_R_world_trunk(tc)),
            phase=self.phase_at(tc),
        )


def _sample_grid(
    phases: tuple[SupportPhase, ...], gait: GaitParameters
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Each phase's start and sample period [s] when some phase lasts other than
    its gait's default (a :class:`~udewalk.planning.steering.WalkTiming`); None
    when all samples are ``gait.dt`` from the walk's start."""
    n = gait.single_support_timesteps
    counts = [
        n
        if not p.is_double
        else round(
            (
                gait.startend_double_support_ratio
                if k in (0, len(phases) - 1)
                else gait.double_support_ratio
            )
            * n
        )
        for k, p in enumerate(phases)
    ]
    dts = np.array([p.duration / c for p, c in zip(phases, counts, strict=True)])
    if np.all(np.abs(dts - gait.dt) <= SAME_DURATION * gait.dt):
        return None
    return np.array([p.t_start for p in phases]), dts


def _phases_of(
    trajectory: placo.WPGTrajectory | WindowedTrajectory, gait: GaitParameters
) -> tuple[SupportPhase, ...]:
    phases: list[SupportPhase] = []
    t = float(trajectory.t_start)
    t_end = float(trajectory.t_end)
    while t < t_end - 1e-9:
        inside = t + 1e-6
        t_start = float(trajectory.get_part_t_start(inside))
        t_stop = float(trajectory.get_part_t_end(inside))
        support = trajectory.get_support(inside)
        footsteps: tuple[Footstep, ...] = to_footsteps(support.footsteps)
        stance: Stance = "double" if support.is_both() else footsteps[0].side
        polygon = SupportPolygon.of_feet(
            [f.T_world_sole for f in footsteps], gait.foot_length, gait.foot_width
        )
        phases.append(SupportPhase(t_start, t_stop, stance, footsteps, polygon))
        if t_stop <= t + 1e-9:
            raise PlanningError(f"PlaCo trajectory has an empty support part at t={t:.3f} s")
        t = t_stop
    return tuple(phases)


class PlacoWalkPlanner:
    """Plans a straight walk with PlaCo: footsteps, then the CoM/ZMP reference.

    The generator (``placo.WalkPatternGenerator``) solves one jerk QP over the
    support sequence of a walk of up to ``WINDOW_STEPS + PREVIEW_STEPS`` steps, and
    a longer walk window by window (:class:`WindowedTrajectory`: the planning cost
    grows linearly with the steps); its ZMP is then checked densely against the support
    polygons (:func:`~udewalk.planning.zmp_check.require_zmp_in_support`).
    Then the dynamics filter (:mod:`udewalk.planning.dynamics_filter`) runs the
    plan through the walk's IK from the robot's pose (first a coarse screening
    pass: a plan whose whole-body ZMP stays well inside needs no other, as on
    Talos), and where the whole body's ZMP would leave the soles it corrects the CoM (a
    :class:`~udewalk.planning.dynamics_filter.CorrectedWalkReference`, checked
    densely again); a plan whose whole-body ZMP stays inside is returned as is.

    Args:
        robot: PlaCo robot in its initial pose (feet and CoM are read from it).
        gait: Gait parameters.
        footstep_planner: ``"repetitive"`` or ``"naive"``.
        check_dt: Period of the dense ZMP check [s].
        dynamics_filter: Settings of the dynamics filter; None plans the LIPM only.
        whole_body_pass: The filter's whole-body pass at a given period (the
            walking layer's
            :func:`~udewalk.walking.whole_body_pass.whole_body_pass` of ``robot``);
            None plans the LIPM only.
    """

    def __init__(
        self,
        robot: placo.HumanoidRobot,
        gait: GaitParameters,
        footstep_planner: str = "repetitive",
        check_dt: float = DEFAULT_CHECK_DT,
        dynamics_filter: DynamicsFilterSettings | None = DEFAULT_DYNAMICS_FILTER,
        whole_body_pass: WholeBodyPass | None = None,
    ) -> None:
        self.robot = robot
        self.gait = gait
        self.footstep_planner = footstep_planner
        self.check_dt = positive("check_dt", check_dt)
        self.dynamics_filter = dynamics_filter
        self.whole_body_pass = whole_body_pass

    def plan(
        self,
        steps: int,
        step_length: float,
        *,
        T_world_left: ArrayLike | None = None,
        T_world_right: ArrayLike | None = None,
        p_world_com: ArrayLike | None = None,
        first_swing: Side = "left",
    ) -> PlacoWalkReference | CorrectedWalkReference:
        """Plan ``steps`` steps of ``step_length`` [m], starting and ending in double support.

        Args:
            steps: Number of steps (> 0).
            step_length: Forward offset between successive footsteps [m].
            T_world_left: Initial left sole (default: the robot's), shape (4, 4).
            T_world_right: Initial right sole (default: the robot's), shape (4, 4).
            p_world_com: Initial CoM [m] (default: the robot's), shape (3,).
            first_swing: Foot that swings first.

        Raises:
            InvalidParameterError: Bad ``steps`` or ``step_length``.
            PlanningError: PlaCo fails, or the ZMP leaves the support polygon.
            SolverError: The IK diverges on the dynamics filter's pass.
        """
        if isinstance(steps, bool) or not isinstance(steps, int) or steps <= 0:
            raise InvalidParameterError("steps", steps, "must be a positive integer")
        T_left = np.asarray(self.robot.get_T_world_left() if T_world_left is None else T_world_left)
        T_right = np.asarray(
            self.robot.get_T_world_right() if T_world_right is None else T_world_right
        )
        parameters = self.gait.to_placo(planned_timesteps=self._horizon(steps))
        plan, placo_steps = plan_footsteps(
            self.gait,
            parameters,
            T_left,
            T_right,
            steps=steps,
            step_length=step_length,
            first_swing=first_swing,
            planner=self.footstep_planner,
        )
        return self._plan_supports(plan, placo_steps, parameters, p_world_com)

    def plan_along(
        self,
        footstep_plan: FootstepPlan,
        *,
        p_world_com: ArrayLike | None = None,
        timing: WalkTiming | None = None,
    ) -> PlacoWalkReference | CorrectedWalkReference:
        """Plan the CoM/ZMP along given footsteps (e.g. :func:`footsteps_from_command`'s).

        Args:
            footstep_plan: The two initial soles (flying foot first), then one
                footstep per step, alternating sides.
            p_world_com: Initial CoM [m] (default: the robot's), shape (3,).
            timing: Each support's duration and each step's swing height (a
                command walk's per-segment gait, :class:`CommandFootsteps.timing
                <udewalk.planning.steering.CommandFootsteps>`); None: the gait's.
                PlaCo's generator gives each support its duration (its
                ``Support.time_ratio``: the gait's samples, stretched) in one QP, so
                the CoM and the swings flow on across a change of timing; a
                change of swing height starts a new window (:func:`_generate`).

        Raises:
            InvalidParameterError: ``timing`` of another number of steps.
            PlanningError: Two successive footsteps on one side, PlaCo fails, or
                the ZMP leaves the support polygon.
            SolverError: The IK diverges on the dynamics filter's pass.
        """
        footsteps = footstep_plan.footsteps
        for i in range(1, len(footsteps)):
            if footsteps[i].side == footsteps[i - 1].side:
                raise PlanningError(f"footstep {i} is on the same side as footstep {i - 1}")
        _check_timing(timing, footstep_plan.steps)
        parameters = self.gait.to_placo(planned_timesteps=self._horizon(footstep_plan.steps))
        placo_steps = to_placo_footsteps(footsteps, self.gait)
        return self._plan_supports(footstep_plan, placo_steps, parameters, p_world_com, timing)

    def replan_along(
        self,
        reference: WalkReference,
        footstep_plan: FootstepPlan,
        t_replan: float,
        *,
        timing: WalkTiming | None = None,
    ) -> PlacoWalkReference | CorrectedWalkReference:
        """``reference`` until ``t_replan``, then replanned along ``footstep_plan``.

        ``t_replan`` is the start of a double support of ``reference``, whose
        footsteps up to it are ``footstep_plan``'s (and, given ``timing``, whose
        supports up to it last ``timing``'s durations). The generator replans from
        ``reference``'s PlaCo CoM position, velocity and acceleration there, in
        windows to the end, each support the duration of ``timing`` (None: the
        gait's); a dynamics filter's correction of the old plan fades
        out over :data:`CORRECTION_FADE` s after ``t_replan`` (the filter's
        whole-body pass is not run again). Nothing jumps at ``t_replan``: both
        feet stand on the same footsteps in both plans.

        Raises:
            InvalidParameterError: ``reference`` is not PlaCo's (or its corrected
                form), ``t_replan`` is not the start of a double support, or
                ``timing`` is of another number of steps.
            PlanningError: PlaCo fails, or the ZMP leaves the support polygon.
        """
        import placo

        correction = None
        base = reference
        if isinstance(reference, CorrectedWalkReference):
            base, correction = reference.base, reference.correction
        if not isinstance(base, PlacoWalkReference):
            raise InvalidParameterError("reference", type(reference).__name__, "not PlaCo's plan")
        index = next(
            (i for i, p in enumerate(base.phases) if abs(p.t_start - t_replan) < 1e-9), None
        )
        if index is None or not base.phases[index].is_double or index == 0:
            raise InvalidParameterError(
                "t_replan", t_replan, "must be the start of a double support between steps"
            )
        gait = self.gait
        _check_timing(timing, footstep_plan.steps)
        parameters = gait.to_placo(planned_timesteps=self._horizon(footstep_plan.steps))
        placo_steps = to_placo_footsteps(footstep_plan.footsteps, gait)
        try:
            supports = placo.FootstepsPlanner.make_supports(
                placo_steps, 0.0, True, parameters.has_double_support(), True
            )
            if len(supports) != len(base.phases):
                raise InvalidParameterError(
                    "footstep_plan", footstep_plan.steps, f"needs {base.footstep_plan.steps} steps"
                )
            generator = placo.WalkPatternGenerator(self.robot, parameters)
            heights = _apply_timing(generator, parameters, supports, timing)
            old = base.trajectory
            starts, trajectories = (
                (old.starts, old.trajectories)
                if isinstance(old, WindowedTrajectory)
                else ([old.t_start], [old])
            )
            keep = [i for i, t in enumerate(starts) if t < t_replan - 1e-9]
            windowed = _generate(
                generator,
                supports,
                None,
                first=index,
                previous=(
                    [starts[i] for i in keep],
                    [trajectories[i] for i in keep],
                    base.trajectory_at(t_replan),
                    t_replan,
                ),
                swing=None if heights is None else (parameters, heights),
            )
        except RuntimeError as exc:
            raise PlanningError(f"PlaCo's walk pattern generator failed: {exc}") from exc
        new = PlacoWalkReference(
            windowed,
            gait,
            footstep_plan,
            keep_alive=(*base._keep_alive, parameters, generator, supports, placo_steps),
        )
        out: PlacoWalkReference | CorrectedWalkReference = new
        if correction is not None:
            out = CorrectedWalkReference(new, correction.faded(t_replan, CORRECTION_FADE))
        out.zmp_check = require_zmp_in_support(out, self.check_dt)
        return out

    def _horizon(self, steps: int) -> int:
        """Generator samples of one window of a walk of ``steps`` steps."""
        gait = self.gait
        window = min(steps, WINDOW_STEPS + PREVIEW_STEPS)
        return math.ceil(gait.walk_duration(window) / gait.dt) + gait.single_support_timesteps

    def _plan_supports(
        self,
        plan: FootstepPlan,
        placo_steps: object,
        parameters: placo.HumanoidParameters,
        p_world_com: ArrayLike | None,
        timing: WalkTiming | None = None,
    ) -> PlacoWalkReference | CorrectedWalkReference:
        import placo

        com = finite_array(
            "p_world_com", self.robot.com_world() if p_world_com is None else p_world_com, (3,)
        )
        gait = self.gait
        try:
            supports = placo.FootstepsPlanner.make_supports(
                placo_steps, 0.0, True, parameters.has_double_support(), True
            )
            generator = placo.WalkPatternGenerator(self.robot, parameters)
            heights = _apply_timing(generator, parameters, supports, timing)
            trajectory = _generate(
                generator, supports, com, swing=None if heights is None else (parameters, heights)
            )
        except RuntimeError as exc:
            raise PlanningError(f"PlaCo's walk pattern generator failed: {exc}") from exc
        reference = PlacoWalkReference(
            trajectory, gait, plan, keep_alive=(parameters, generator, supports, placo_steps)
        )
        expected = gait.walk_duration(plan.steps) if timing is None else timing.duration
        if abs(reference.t_end - expected) > 1e-6:
            raise PlanningError(
                f"PlaCo planned {reference.t_end:.3f} s of walk, expected {expected:.3f} s"
            )
        reference.zmp_check = require_zmp_in_support(reference, self.check_dt)
        settings, whole_body = self.dynamics_filter, self.whole_body_pass
        if settings is None or whole_body is None:
            return reference
        result = dynamics_filter(
            reference,
            whole_body(settings.pass_dt),
            settings.pass_dt,
            settings=settings,
            screen=None if settings.screen_dt is None else whole_body(settings.screen_dt),
        )
        reference.filter_result = result
        corrected = result.reference
        if not isinstance(corrected, CorrectedWalkReference):
            return reference
        corrected.zmp_check = require_zmp_in_support(corrected, self.check_dt)
        corrected.filter_result = result
        return corrected


def to_placo_footsteps(footsteps: tuple[Footstep, ...], gait: GaitParameters) -> placo.Footsteps:
    """:class:`Footstep` as PlaCo footsteps (a ``placo.Footsteps`` vector) of ``gait``'s soles."""
    import placo

    out = placo.Footsteps()
    for footstep in footsteps:
        f = placo.Footstep(gait.foot_width, gait.foot_length)
        f.side = (
            placo.HumanoidRobot_Side.left
            if footstep.side == "left"
            else placo.HumanoidRobot_Side.right
        )
        f.frame = np.array(footstep.T_world_sole)
        out.append(f)
    return out


def _check_timing(timing: WalkTiming | None, steps: int) -> None:
    if timing is None:
        return
    if not isinstance(timing, WalkTiming):
        raise InvalidParameterError("timing", timing, "must be a WalkTiming or None")
    if timing.steps != steps:
        raise InvalidParameterError(
            "timing", timing.steps, f"has its steps, not the plan's {steps}"
        )


def _apply_timing(
    generator: placo.WalkPatternGenerator,
    parameters: placo.HumanoidParameters,
    supports: placo.Supports,
    timing: WalkTiming | None,
) -> list[float] | None:
    """Give each of ``supports`` its ``timing`` duration: PlaCo stretches a support's
    default duration and its samples by ``Support.time_ratio`` (placo 0.10.2,
    ``WalkPatternGenerator::plan_com``: duration = default x time_ratio, the same
    number of samples; the swing of a single support over that duration). A
    support of its default duration is left alone (bit for bit the gait's walk).

    Returns:
        The swing height of each support (that of its step; a double support the
        next step's) when the steps' heights differ, else None (the gait's, or
        the one height of ``timing``, set on the generator's ``parameters``).
    """
    if timing is None:
        return None
    items = list(supports)
    if len(items) != len(timing.support_durations):
        raise InvalidParameterError(
            "timing", len(timing.support_durations), f"needs {len(items)} supports"
        )
    for support, duration in zip(items, timing.support_durations, strict=True):
        default = float(generator.support_default_duration(support))
        if abs(duration - default) > SAME_DURATION * default:
            support.time_ratio = duration / default
    heights = timing.swing_heights
    if len(set(heights)) == 1:
        if heights[0] != parameters.walk_foot_height:
            parameters.walk_foot_height = heights[0]
        return None
    return [heights[min(i // 2, len(heights) - 1)] for i in range(len(items))]


def _window(supports: placo.Supports, first: int, count: int) -> placo.Supports:
    import placo

    out = placo.Supports()
    for support in list(supports)[first : first + count]:
        out.append(support)
    return out


def _generate(
    generator: placo.WalkPatternGenerator,
    supports: placo.Supports,
    com: NDArray[np.float64] | None,
    *,
    first: int = 0,
    previous: tuple[list[float], list[placo.WPGTrajectory], placo.WPGTrajectory, float]
    | None = None,
    swing: tuple[placo.HumanoidParameters, list[float]] | None = None,
) -> placo.WPGTrajectory | WindowedTrajectory:
    """The generator's trajectory along ``supports``, in windows when they are many
    (:class:`WindowedTrajectory`); one QP when one window holds the walk.

    ``supports`` alternate double and single supports: ``2 n + 1`` of them for
    ``n`` steps, a double support first and last.

    Args:
        generator: PlaCo's generator.
        supports: The supports.
        com: Initial CoM (a new plan).
        first: Index of the support to start from (a replan: a double support).
        previous: A replan's kept segments (starts, trajectories), the trajectory
            to replan from and the time ``supports[first]`` starts.
        swing: The generator's parameters and each support's swing height, when
            the steps' heights differ: PlaCo draws every swing of one call at the
            parameters' ``walk_foot_height``, so a window keeps only steps of one
            height (the next window starts at the double support before the
            first other one) and is planned with it.
    """
    n = len(supports)
    span = 2 * (WINDOW_STEPS + PREVIEW_STEPS) + 1  # ends in a double support
    heights = None if swing is None else swing[1]

    def kept(first: int) -> int:
        """Supports the window from ``first`` keeps (up to WINDOW_STEPS steps)."""
        steps = 1
        while steps < WINDOW_STEPS and (
            heights is None
            or (first + 2 * steps + 1 < n and heights[first + 2 * steps + 1] == heights[first + 1])
        ):
            steps += 1
        return 2 * steps

    def last(first: int) -> bool:
        """Whether the window from ``first`` holds the rest of the walk."""
        return first + span >= n and (heights is None or len(set(heights[first + 1 : n : 2])) <= 1)

    def height(first: int) -> None:
        if swing is not None:
            swing[0].walk_foot_height = swing[1][first + 1]

    height(first)
    if previous is None:
        assert com is not None
        if n <= span and last(0):
            return generator.plan(supports, com, 0.0)
        trajectory = generator.plan(_window(supports, 0, span), com, 0.0)
        starts, trajectories = [0.0], [trajectory]
    else:
        kept_starts, kept_trajectories, old, t_replan = previous
        trajectory = generator.replan(_window(supports, first, span), old, t_replan)
        if not trajectory.replan_success:
            raise PlanningError(f"PlaCo's walk pattern generator failed to replan at t={t_replan}")
        starts, trajectories = [*kept_starts, t_replan], [*kept_trajectories, trajectory]
    while not last(first):
        t = starts[-1]
        keep = kept(first)
        for _ in range(keep):  # to the double support after the kept steps
            t = float(trajectory.get_part_t_end(t + 1e-6))
        first += keep
        height(first)
        trajectory = generator.replan(_window(supports, first, span), trajectory, t)
        if not trajectory.replan_success:
            raise PlanningError(f"PlaCo's walk pattern generator failed to replan at t={t:.3f} s")
        starts.append(t)
        trajectories.append(trajectory)
    return WindowedTrajectory(starts, trajectories)
