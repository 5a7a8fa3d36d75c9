"""The one run loop: a walking controller against a plant, for a scenario.

Every tick: the plant is measured (``(q, v)``, the model's conventions), the
controller turns the measurement into a :class:`~udewalk.walking.JointCommand`,
the plant applies it with the pushes of its schedule, and the recorder logs the
measured state, the controller's internals and the plant's ground truth. The
ground truth goes to the recorder and the balance watch, never back to the
controller. The loop's wall time is split into the controller's and the
plant's share per tick (``ctrl_time``, ``plant_time``).

Python's garbage collector stops the loop while it runs: a collection of the
older generations walks every container object the process holds (a loaded
robot and its plans are tens of thousands), a millisecond or more on Talos. The
loop therefore collects once after the set-up and freezes what is left
(``gc.freeze()``: moved out of the collector's sight), so that a collection
inside a tick walks only what the run itself made; the freeze is undone when
the run ends (:func:`frozen_setup`). A program that runs the controller in its
own real-time loop should do the same: ``gc.collect(); gc.freeze()`` after
building the controller and the plant, before the first tick.
"""

from __future__ import annotations

import contextlib
import gc
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, Protocol

from udewalk.metrics.balance import BalanceOutcome, BalanceWatch, soles_dcm_margin
from udewalk.planning.support_polygon import SoleRectangles
from udewalk.plants.base import PlantTruth
from udewalk.plants.mujoco_plant import JointState
from udewalk.runner.recorder import Recorder
from udewalk.runner.scenario import Scenario
from udewalk.walking.joint_command import JointCommand
from udewalk.walking.walking_controller import WalkingController


class JointPlant(Protocol):
    """What the loop needs from a plant (:class:`~udewalk.plants.KinematicPlant`,
    :class:`~udewalk.plants.MujocoPlant`)."""

    @property
    def t(self) -> float: ...

    @property
    def dt(self) -> float: ...

    def measure(self) -> JointState: ...

    def apply(self, command: JointCommand) -> None: ...

    def truth(self) -> PlantTruth: ...


@dataclass(frozen=True)
class Progress:
    """Progress of a running loop (for a progress line).

    Attributes:
        t: Simulated time [s].
        t_end: Simulated time the run covers at least [s].
        wall: Wall time since the loop started [s].
    """

    t: float
    t_end: float
    wall: float

    @property
    def fraction(self) -> float:
        """Fraction done, in [0, 1]."""
        return min(1.0, self.t / self.t_end) if self.t_end > 0 else 1.0


@dataclass(frozen=True, eq=False)
class RunResult:
    """How a run ended, and what it recorded.

    Attributes:
        outcome: ``"completed"`` (no balance decision asked), ``"recovered"``,
            ``"fell"``, ``"not_settled"``, ``"qp_failed"``, ``"ik_diverged"``
            or ``"interrupted"``.
        failure: Time, message (and constraint group) of a failure, else None.
        balance: The balance decision (None without one).
        recorder: The recorded ticks.
        wall: Wall time of the loop [s].
        initial_base_height: Base height at the start [m] (the fall ratio's reference).
    """

    outcome: str
    failure: dict[str, Any] | None
    balance: BalanceOutcome | None
    recorder: Recorder
    wall: float
    initial_base_height: float


@contextlib.contextmanager
def frozen_setup() -> Iterator[None]:
    """Collect the garbage once, then freeze every object alive (``gc.freeze()``) for
    the block: the collections inside it walk only the objects made in it. The
    freeze is undone at the end (``gc.unfreeze()``, the frozen objects go back to the
    oldest generation) unless the caller had frozen objects before: that freeze is
    the caller's to undo."""
    gc.collect()
    own = gc.get_freeze_count() == 0
    gc.freeze()
    try:
        yield
    finally:
        if own:
            gc.unfreeze()


def run(
    controller: WalkingController,
    plant: JointPlant,
    scenario: Scenario,
    recorder: Recorder | None = None,
    *,
    progress: Callable[[Progress], None] | None = None,
    on_tick: Callable[[float, Any, PlantTruth], None] | None = None,
) -> RunResult:
    """Run ``controller`` on ``plant`` for ``scenario``.

    The controller is reset on the plant's first measurement. A failure of the
    controller (infeasible QP, diverged IK), a fall, or a balance decision ends
    the run (see :class:`Scenario`). A ``KeyboardInterrupt`` ends it with
    outcome ``"interrupted"`` and is not raised out: the caller writes what
    was recorded, then raises it again (``result.outcome == "interrupted"``).

    Args:
        controller: The walking controller.
        plant: The plant.
        scenario: Duration and balance decision.
        recorder: Where to log (one of the run's capacity is made when None).
        progress: Called about every 0.1 s of simulated time.
        on_tick: Called after every tick with ``(t, q, truth)`` (e.g. a live viewer).
    """
    dt = plant.dt
    capacity = scenario.ticks(dt)
    state = plant.measure()
    nu = len(state.v) - 6 if controller.config.mode == "dynamics" else 0
    if recorder is None:
        recorder = Recorder(capacity, len(state.q), nu)
    controller.reset(state.q, state.v)
    before = plant.truth()
    initial_base_height = before.base_height
    watch = (
        None
        if scenario.balance_from is None
        else BalanceWatch(
            scenario.criteria, scenario.balance_from, initial_base_height=initial_base_height
        )
    )
    balance_from = math.inf if scenario.balance_from is None else scenario.balance_from
    # Each sole's own rectangle (left, right: the order of T_world_soles).
    rectangles = controller.robot.spec.foot.rectangles
    soles = SoleRectangles(
        [r.length for r in rectangles],
        [r.width for r in rectangles],
        [r.offset for r in rectangles],
    )
    in_contact: dict[tuple[bool, ...], list[int]] = {}  # feet_in_contact -> sole indices
    mass = controller.robot.mass
    outcome, failure = "completed", None
    progress_every = max(1, int(round(0.1 / dt)))
    n_duration = int(math.floor(scenario.duration / dt + 1e-9)) + 1
    fall = getattr(plant, "fall", None)
    clock = time.perf_counter
    measure, step, apply, truth = plant.measure, controller.step, plant.apply, plant.truth
    add = recorder.add
    # The set-up's objects frozen out of the collector's walks (module docstring).
    with frozen_setup():
        wall_start = clock()
        try:
            for k in range(capacity):
                tick_start = clock()
                state = measure()
                measured = clock()
                command = step(state.t, state.q, state.v)
                commanded = clock()
                status = controller.status
                if not command.ok or status is None:
                    outcome = command.failure or "qp_failed"
                    failure = {
                        "t": state.t,
                        "message": command.message,
                        "constraint_group": command.constraint_group,
                    }
                    break
                apply(command)
                plant_time = (measured - tick_start) + (clock() - commanded)
                after = truth()
                margin = math.nan
                if watch is not None and after.t >= balance_from - 1e-9:
                    touching = tuple(after.feet_in_contact.tolist())
                    contact = in_contact.get(touching)
                    if contact is None:
                        contact = in_contact[touching] = [k for k, c in enumerate(touching) if c]
                    margin = soles_dcm_margin(
                        soles, after.p_world_com, after.v_world_com, after.T_world_soles, contact
                    )
                add(
                    t=state.t,
                    q=state.q,
                    com=before.p_world_com,
                    status=status,
                    command=command,
                    before=before,
                    after=after,
                    mass=mass,
                    dcm_margin=margin,
                    ctrl_time=commanded - measured,
                    plant_time=plant_time,
                )
                before = after
                if on_tick is not None:
                    on_tick(state.t, state.q, after)
                if progress is not None and k % progress_every == 0:
                    progress(Progress(state.t, scenario.duration, clock() - wall_start))
                if fall is not None and fall.fallen:
                    outcome, failure = "fell", {"t": fall.t, "message": fall.reason}
                    break
                if watch is not None:
                    decision = watch.update(
                        after.t,
                        after.base_height,
                        after.base_tilt,
                        math.hypot(after.v_world_com[0], after.v_world_com[1]),
                        margin,
                        after.non_foot_contact,
                    )
                    if decision == "fell":
                        decided = watch.outcome
                        outcome = "fell"
                        failure = {
                            "t": after.t,
                            "message": decided.fall_reason if decided else "fell",
                        }
                        break
                    if decision is not None and k + 1 >= n_duration:
                        outcome = decision
                        break
                elif k + 1 >= n_duration:
                    break
        except KeyboardInterrupt:
            outcome = "interrupted"
    wall = time.perf_counter() - wall_start
    if progress is not None and recorder.n and outcome != "interrupted":
        with contextlib.suppress(KeyboardInterrupt):  # a second interrupt: the run has ended
            progress(Progress(recorder.t[recorder.n - 1], scenario.duration, wall))
    balance = None if watch is None else watch.outcome
    if watch is not None and balance is None and outcome not in ("interrupted",):
        # Recorded to the end of the horizon without a decision, or cut short.
        balance = BalanceOutcome("not_settled", float(recorder.t[max(recorder.n - 1, 0)]))
        if outcome == "completed":
            outcome = "not_settled"
    return RunResult(outcome, failure, balance, recorder, wall, initial_base_height)
