"""The resumed walk's plan, made off the control tick.

After a recovery the walk resumes along a new PlaCo plan (the rest of its
footsteps from the landed feet). Planning it costs tens of milliseconds of CPU
(Talos: the generator's QP ~20 ms, the dynamics filter's whole-body pass ~40 ms,
the ZMP check ~4 ms), a few dozen control periods, and PlaCo 0.10.2's
``WalkPatternGenerator.plan`` holds the GIL for the whole call (a thread planning
Talos' walk keeps the main thread's Python loop from running for ~170 ms of its
~190 ms: ``scripts/placo_gil.py``), so a thread does not take it off the tick.

The walking controller asks for the plan when the robot is at rest (the resume
condition) and switches to it a fixed simulated latency later
(:data:`~udewalk.walking.walking_controller.RESUME_LATENCY`). The plan is made by
one of two planners with the same answer, bit for bit:

- :class:`InlineResumePlanner`: in the tick that asks (the reference mode);
- :class:`ProcessResumePlanner`: in a child process (``python -m
  udewalk.walking._resume_worker``) holding its own copy of the planner, given
  the PlaCo robot's state with each request. The plan comes back as its samples on
  the control grid (:class:`~udewalk.planning.sampled_reference.SampledWalkReference`:
  PlaCo's objects do not pickle), which the inline planner makes too.

A plan that fails (PlaCo, the ZMP check, the dynamics filter's IK, or the child
process itself) is a :class:`ResumeResult` with its ``error``, never an
exception: the controller records it in ``resume_failures``.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import pickle
import shutil
import subprocess
import sys
import tempfile
import time
import weakref
from dataclasses import dataclass
from multiprocessing.connection import Connection
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from udewalk.errors import InvalidParameterError, PlanningError, SolverError
from udewalk.planning.dynamics_filter import DynamicsFilterSettings
from udewalk.planning.footsteps import FootstepPlan
from udewalk.planning.gait import GaitParameters
from udewalk.planning.placo_planner import PlacoWalkPlanner
from udewalk.planning.sampled_reference import SampledWalkReference
from udewalk.planning.steering import WalkTiming

if TYPE_CHECKING:
    import placo

    from udewalk.robots import RobotSpec

#: How long :meth:`ProcessResumePlanner.close` waits for the child to exit [s].
CLOSE_TIMEOUT = 5.0

#: Thread-pool sizes set to 1 in the child's environment.
_SINGLE_THREAD = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")

#: The child's niceness above its parent's: the control loop keeps the CPU.
CHILD_NICENESS = 10


@dataclass(frozen=True, eq=False)
class PlacoRobotState:
    """What a PlaCo ``HumanoidRobot`` holds that a plan may read: its configuration,
    velocities and accelerations, support side and support frame."""

    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qdd: NDArray[np.float64]
    support_side: str
    support_is_both: bool
    T_world_support: NDArray[np.float64]

    @classmethod
    def of(cls, robot: placo.HumanoidRobot) -> PlacoRobotState:
        """``robot``'s state now (copies)."""
        state = robot.state
        return cls(
            np.array(state.q),
            np.array(state.qd),
            np.array(state.qdd),
            str(robot.support_side.name),
            bool(robot.support_is_both),
            np.array(robot.get_T_world_support()),
        )

    def apply(self, robot: placo.HumanoidRobot) -> None:
        """Put ``robot`` in this state (its kinematics updated)."""
        state = robot.state
        state.q, state.qd, state.qdd = np.array(self.q), np.array(self.qd), np.array(self.qdd)
        robot.update_support_side(self.support_side)
        robot.support_is_both = self.support_is_both
        robot.set_T_world_support(np.array(self.T_world_support))
        robot.update_kinematics()


@dataclass(frozen=True, eq=False)
class PlannerSetup:
    """What builds a :class:`~udewalk.planning.placo_planner.PlacoWalkPlanner` equal
    to the walking controller's (in the child process).

    Attributes:
        spec: The robot's spec (``load_robot(spec)``).
        gait: The planner's gait.
        footstep_planner: Its footstep planner.
        check_dt: Its ZMP check period [s].
        dynamics_filter: Its dynamics filter settings.
        whole_body: Whether it has the filter's whole-body pass.
    """

    spec: RobotSpec
    gait: GaitParameters
    footstep_planner: str
    check_dt: float
    dynamics_filter: DynamicsFilterSettings | None
    whole_body: bool

    @classmethod
    def of(cls, spec: RobotSpec, planner: PlacoWalkPlanner) -> PlannerSetup:
        """The setup of ``planner`` (for robot ``spec``)."""
        return cls(
            spec,
            planner.gait,
            planner.footstep_planner,
            planner.check_dt,
            planner.dynamics_filter,
            planner.whole_body_pass is not None,
        )

    def build(self) -> PlacoWalkPlanner:
        """A planner on a new PlaCo robot of the spec."""
        from udewalk.robots import load_robot
        from udewalk.walking.whole_body_pass import whole_body_pass

        robot = load_robot(self.spec).make_placo_robot()
        return PlacoWalkPlanner(
            robot,
            self.gait,
            self.footstep_planner,
            check_dt=self.check_dt,
            dynamics_filter=self.dynamics_filter,
            whole_body_pass=whole_body_pass(robot) if self.whole_body else None,
        )


@dataclass(frozen=True, eq=False)
class ResumeRequest:
    """A resumed walk to plan: ``PlacoWalkPlanner.plan_along(footstep_plan,
    p_world_com=p_world_com, timing=timing)`` from the PlaCo robot in ``state``,
    sampled every ``dt``."""

    footstep_plan: FootstepPlan
    p_world_com: NDArray[np.float64]
    timing: WalkTiming | None
    state: PlacoRobotState
    dt: float


@dataclass(frozen=True, eq=False)
class ResumeResult:
    """A planned resumed walk, or why there is none.

    Attributes:
        reference: The plan from its own ``t = 0``, sampled (None on failure).
        error: What failed (None on success).
        cpu_time: CPU time of planning and sampling, where it ran [s].
        lost: The child process was lost before it answered (the plan itself did
            not fail: the caller may make it elsewhere).
    """

    reference: SampledWalkReference | None
    error: str | None
    cpu_time: float
    lost: bool = False


def plan_resumed(planner: PlacoWalkPlanner, request: ResumeRequest) -> ResumeResult:
    """``request`` planned by ``planner`` (its robot put in the request's state):
    what both resume planners run. Errors of the plan are returned, not raised."""
    start = time.thread_time()
    try:
        request.state.apply(planner.robot)
        plan = planner.plan_along(
            request.footstep_plan, p_world_com=request.p_world_com, timing=request.timing
        )
        reference: SampledWalkReference | None = SampledWalkReference(plan, request.dt)
        error = None
    except (PlanningError, InvalidParameterError, SolverError) as exc:
        reference, error = None, str(exc)
    return ResumeResult(reference, error, time.thread_time() - start)


class InlineResumePlanner:
    """Plans in the tick that asks (:func:`plan_resumed` on the controller's planner)."""

    mode = "inline"
    #: Never waits [s].
    wait = 0.0

    def __init__(self, planner: PlacoWalkPlanner) -> None:
        self.planner = planner
        self._result: ResumeResult | None = None

    def advance(self) -> None:
        """Nothing to take in."""

    def prepare(self) -> None:
        """Nothing to start."""

    def submit(self, request: ResumeRequest) -> None:
        """Plan ``request`` now."""
        self._result = plan_resumed(self.planner, request)

    def result(self) -> ResumeResult:
        """The plan of the last request."""
        assert self._result is not None, "submit() first"
        result, self._result = self._result, None
        return result

    def cancel(self) -> None:
        """Forget the last request."""
        self._result = None

    def release(self) -> None:
        """Nothing to stop."""

    def close(self) -> None:
        """Nothing to stop."""


def _stop(process: subprocess.Popen[bytes], connections: list[Connection], directory: str) -> None:
    """Close the pipes (the child reads end-of-file and exits), wait for it (killed
    after :data:`CLOSE_TIMEOUT`), remove its folder."""
    for connection in connections:
        connection.close()
    try:
        process.wait(timeout=CLOSE_TIMEOUT)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
    shutil.rmtree(directory, ignore_errors=True)


def _shared_folder() -> str:
    """A new folder for the plans' arrays, in memory (``/dev/shm``) where there is one."""
    shm = "/dev/shm"
    return tempfile.mkdtemp(
        prefix="udewalk-resume-",
        dir=shm if os.path.isdir(shm) and os.access(shm, os.W_OK) else None,
    )


class ProcessResumePlanner:
    """Plans in a child process with its own copy of the controller's planner.

    :meth:`prepare` starts the child (``python -m udewalk.walking._resume_worker``,
    its start-up, ~1.5 s of wall time on Talos, runs beside the control loop); the
    requests and the plans go through two pipes, the plans' feet and trunk
    arrays (~3 MB for Talos' 6 steps) through a file in memory (``/dev/shm``)
    that is mapped, not read, so that taking the plan costs the tick no copy
    (:meth:`~udewalk.planning.sampled_reference.SampledWalkReference.store_poses`).
    The child exits when its
    request pipe closes (:meth:`close`, the planner garbage-collected, the
    interpreter exiting, or this process killed), so it outlives no parent.

    Args:
        setup: What builds the planner.
    """

    mode = "process"

    def __init__(self, setup: PlannerSetup) -> None:
        self.setup = setup
        self._process: subprocess.Popen[bytes] | None = None
        self._requests: Connection | None = None
        self._results: Connection | None = None
        self._finalizer: weakref.finalize | None = None
        self._ids = itertools.count()
        self._folder: str | None = None
        # The answer being taken in (advance): its bytes, its object, then itself.
        self._bytes: bytes | None = None
        self._received: tuple[int, ResumeResult] | None = None
        self._answer: ResumeResult | None = None
        #: How long the last result() waited for the child [s] (wall time).
        self.wait = 0.0
        self._waiting: int | None = None  # the request whose answer is wanted
        # Made once here, not in the tick that starts the child.
        package_root = str(Path(__file__).resolve().parents[2])
        self._env = dict(os.environ)
        self._env["PYTHONPATH"] = os.pathsep.join(
            p for p in (package_root, self._env.get("PYTHONPATH", "")) if p
        )
        # One thread each for the child's BLAS / OpenMP pools: their worker threads
        # spin and took the control loop's core (Talos, 2 cores: 4.7 ms ticks).
        for name in _SINGLE_THREAD:
            self._env[name] = "1"
        self._setup_bytes = pickle.dumps(setup)

    def __getstate__(self) -> dict[str, Any]:
        # A copy (a pickled controller) starts a child of its own when it needs one.
        return {"setup": self.setup}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state["setup"])  # type: ignore[misc]

    @property
    def running(self) -> bool:
        """Whether the child process is running."""
        return self._process is not None and self._process.poll() is None

    def prepare(self) -> None:
        """Start the child process unless it runs (it builds its planner meanwhile)."""
        if self._requests is not None and self.running:
            return
        self.close()
        self._folder = _shared_folder()
        request_read, request_write = os.pipe()
        result_read, result_write = os.pipe()
        try:
            process = subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "udewalk.walking._resume_worker",
                    str(request_read),
                    str(result_write),
                ],
                pass_fds=(request_read, result_write),
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,  # PlaCo's prints would mix into a --json output
                env=self._env,
            )
        finally:
            os.close(request_read)
            os.close(result_write)
        self._process = process
        self._requests = Connection(request_write, readable=False)
        self._results = Connection(result_read, writable=False)
        self._finalizer = weakref.finalize(
            self, _stop, process, [self._requests, self._results], self._folder
        )
        self._requests.send_bytes(self._setup_bytes)
        self._requests.send(self._folder)

    def submit(self, request: ResumeRequest) -> None:
        """Send ``request`` to the child (started if it is not)."""
        self.prepare()
        assert self._requests is not None
        ident = next(self._ids)
        with contextlib.suppress(OSError):  # the child is gone: result() says so
            self._requests.send((ident, request))
        self._waiting = ident

    def advance(self) -> None:
        """One step of taking the answer in, if it has come: its bytes, then the
        object, then the mapping of its arrays, one per call (each a fraction of a
        millisecond: a tick of the wait calls it, so the switch costs little)."""
        if self._waiting is None or self._answer is not None or self._results is None:
            return
        if self._received is None:
            if self._bytes is not None:
                self._received = pickle.loads(self._bytes)
                self._bytes = None
                return
            try:
                if self._results.poll(0):
                    self._bytes = self._results.recv_bytes()
            except (EOFError, OSError):
                pass  # result() says so
            return
        got, result = self._received
        self._received = None
        if result.reference is not None:
            result.reference.load_poses()
        if got == self._waiting:
            self._answer = result
        # else an answer to a cancelled request, dropped

    def result(self) -> ResumeResult:
        """The answer to the last request, waiting for it if it is not there yet
        (:attr:`wait`: how long, wall time [s])."""
        assert self._waiting is not None, "submit() first"
        self.wait = 0.0
        try:
            while self._answer is None:
                if self._bytes is None and self._received is None:
                    assert self._results is not None
                    start = time.perf_counter()
                    self._results.poll(None)
                    self.wait += time.perf_counter() - start
                    self._bytes = self._results.recv_bytes()
                self.advance()
        except Exception as exc:  # noqa: BLE001 - the child died: a failed plan
            code = None if self._process is None else self._process.poll()
            self.close()
            return ResumeResult(
                None,
                f"the resume planning process exited (code {code}): {exc!r}",
                0.0,
                lost=True,
            )
        result, self._answer, self._waiting = self._answer, None, None
        return result

    def cancel(self) -> None:
        """Forget the last request (its answer is dropped when it comes)."""
        self._waiting = None
        self._answer = None

    def release(self) -> None:
        """Close the pipes without waiting: the child exits by itself (reaped by the
        next :meth:`prepare` or :meth:`close`, or at exit)."""
        for connection in (self._requests, self._results):
            if connection is not None:
                connection.close()
        self._requests = self._results = None
        self._waiting = self._bytes = self._received = self._answer = None
        if self._folder is not None:
            shutil.rmtree(self._folder, ignore_errors=True)
            self._folder = None

    def close(self) -> None:
        """Stop the child process (it exits when its pipe closes) and wait for it."""
        if self._finalizer is not None:
            self._finalizer()
        self._process = self._requests = self._results = None
        self._finalizer = None
        self._waiting = self._bytes = self._received = self._answer = None
        self._folder = None


ResumePlanner = InlineResumePlanner | ProcessResumePlanner
