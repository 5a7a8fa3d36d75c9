"""What a tick of the closed loop costs, against the native calls it cannot avoid.

:func:`run_bench` times, in one process:

- the MuJoCo walk (inverse dynamics, torques): every whole tick of the run
  loop, the controller's share of it, and the two native calls of a tick, the
  simulator step (``mujoco.mj_step``, or ``mj_step1`` + ``mj_step2``) and the
  whole-body QP (``placo.DynamicsSolver.solve``), timed by wrapping them during
  that same run: their sum per tick is the *native floor*;
- the kinematic walk (inverse kinematics on the kinematic plant) with its IK
  QP (``placo.KinematicsSolver.solve``, timed by wrapping it in that run), and
  PlaCo's own walk loop on the same robot, plan and rate (``WalkTasks`` updated
  from the trajectory, ``KinematicsSolver.solve``, ``update_kinematics``; no
  posture task, so its QP is smaller than the walk's);
- the start-up (robot, plan, controller and plant built, up to the first
  tick), the memory a 60 s walk's recorder takes, and the peak resident size
  of the process;
- what MuJoCo's settings cost: ``mj_step`` replayed from states of the walk
  with the no-slip solver off, an elliptic friction cone, the CG solver,
  without self-collisions (robot geoms that touch the floor only); and what
  the whole-body QP costs under other settings (:class:`QpVariants`).

:func:`bench_ratios` derives the ratios from those figures only; the load of
the machine is recorded with them (``os.getloadavg``), since a timing without
it means little on a shared machine.
"""

from __future__ import annotations

import contextlib
import copy
import math
import os
import resource
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
from numpy.typing import NDArray

from udewalk.runner import Scenario, run
from udewalk.runner.recorder import Recorder

#: Seconds of walk whose recorder size :func:`run_bench` reports.
RECORD_SECONDS = 60.0


class CallTimer:
    """Durations of every call of some functions, wrapped in place while active.

    Args:
        targets: ``(owner, attribute)`` pairs, e.g. ``(mujoco, "mj_step")``.
    """

    def __init__(self, *targets: tuple[Any, str]) -> None:
        self.targets = targets
        self.durations: dict[str, list[float]] = {name: [] for _, name in targets}
        self.on_call: Callable[[str, tuple[Any, ...]], None] | None = None

    @contextlib.contextmanager
    def active(self) -> Iterator[CallTimer]:
        """Wrap the targets for the duration of the block."""
        originals = [(owner, name, getattr(owner, name)) for owner, name in self.targets]
        try:
            for owner, name, original in originals:
                setattr(owner, name, self._wrap(name, original))
            yield self
        finally:
            for owner, name, original in originals:
                setattr(owner, name, original)

    def _wrap(self, name: str, original: Callable[..., Any]) -> Callable[..., Any]:
        log = self.durations[name]
        clock = time.perf_counter

        def timed(*args: Any) -> Any:
            if self.on_call is not None:
                self.on_call(name, args)
            start = clock()
            out = original(*args)
            log.append(clock() - start)
            return out

        return timed

    def total(self, *names: str) -> float:
        """Sum of the durations of ``names`` [s]."""
        return float(sum(sum(self.durations[n]) for n in names))


class QpVariants:
    """The walk's own whole-body QP, solved again under other settings, timed.

    Every ``every``-th tick, once the inverse-dynamics controller has set its
    tasks and before its own solve, :data:`QP_VARIANTS` are solved (PlaCo's
    ``DynamicsSolver.solve``, the unwrapped ``solve``) and timed, each from the
    same tasks and state, after one untimed solve; the settings are restored
    before the tick's own solve, which PlaCo rebuilds from the tasks (the walk
    is unchanged: the bench's test checks it). ``qdd`` of each variant is
    compared with the one of the settings as run. PlaCo's position and
    velocity limits share one pair of rows per joint: turning one off leaves
    the problem's size.

    Args:
        controller: The walk's ``InverseDynamicsController``.
        solve: PlaCo's ``DynamicsSolver.solve`` (unwrapped).
        every: Ticks between samples.
    """

    def __init__(self, controller: Any, solve: Callable[..., Any], every: int = 20) -> None:
        self.controller = controller
        self.solve = solve
        self.every = every
        self.durations: dict[str, list[float]] = {name: [] for name in QP_VARIANTS}
        self.qdd_diff: dict[str, float] = dict.fromkeys(QP_VARIANTS, 0.0)
        self.size: dict[str, tuple[int, int, int]] = {}
        #: Wall time [s] the samples took, by tick (0-based): excluded from the tick figures.
        self.excluded: dict[int, float] = {}
        self._ticks = 0
        self._first_solve = False

    @contextlib.contextmanager
    def active(self) -> Iterator[QpVariants]:
        """Sample the variants during the block (wraps two of the controller's methods)."""
        c = self.controller
        solve_loaded, try_solve = c._solve_loaded, c._try_solve

        def solve_loaded_(*args: Any) -> Any:
            self._first_solve = True
            return solve_loaded(*args)

        def try_solve_() -> Any:
            if self._first_solve:  # the tick's nominal solve (not a relaxed one)
                self._first_solve = False
                self._ticks += 1
                if self._ticks % self.every == 0:
                    start = time.perf_counter()
                    self._sample()
                    self.excluded[self._ticks - 1] = time.perf_counter() - start
            return try_solve()

        c._solve_loaded, c._try_solve = solve_loaded_, try_solve_
        try:
            yield self
        finally:
            del c._solve_loaded, c._try_solve

    def _configure(self, settings: dict[str, bool]) -> None:
        c = self.controller
        g, solver, problem = c.gains, c.solver, c.solver.problem
        solver.enable_velocity_limits(g.velocity_limits and settings.get("velocity_limits", True))
        solver.enable_joint_limits(g.joint_limits and settings.get("joint_limits", True))
        solver.enable_torque_limits(settings.get("torque_limits", True))
        problem.rewrite_equalities = settings.get("rewrite_equalities", self._rewrite)
        problem.use_sparsity = settings.get("use_sparsity", self._sparsity)
        problem.sparse_elimination = settings.get("sparse_elimination", self._elimination)

    def _sample(self) -> None:
        c = self.controller
        problem = c.solver.problem
        self._rewrite, self._sparsity = bool(problem.rewrite_equalities), bool(problem.use_sparsity)
        self._elimination = bool(problem.sparse_elimination)
        clock = time.perf_counter
        reference = None
        try:
            self.solve(c.solver, False)  # untimed: the first solve after Python work runs cold
            for name, settings in QP_VARIANTS.items():
                self._configure(settings)
                start = clock()
                try:
                    result = self.solve(c.solver, False)
                except RuntimeError:
                    result = None
                self.durations[name].append(clock() - start)
                if result is None or not result.success:
                    self.qdd_diff[name] = math.inf
                    continue
                qdd = np.array(result.qdd, dtype=float)
                if reference is None:
                    reference = qdd
                diff = float(np.max(np.abs(qdd - reference)))
                self.qdd_diff[name] = max(self.qdd_diff[name], diff)
                self.size[name] = (
                    int(problem.n_variables),
                    int(problem.n_equalities),
                    int(problem.n_inequalities),
                )
        finally:
            self._configure({})

    def figures(self) -> dict[str, Any]:
        """Per variant: median solve [ms], QP size, largest ``qdd`` difference to ``as_run``."""
        out: dict[str, Any] = {}
        for name in QP_VARIANTS:
            n_var, n_eq, n_ineq = self.size.get(name, (0, 0, 0))
            out[name] = {
                "solve_ms_median": _ms(self.durations[name])["median"],
                "variables": n_var,
                "equalities": n_eq,
                "inequalities": n_ineq,
                "qdd_max_abs_diff": self.qdd_diff[name],
            }
        out["samples"] = len(self.durations["as_run"])
        return out


#: QP settings :class:`QpVariants` times: constraint groups off, PlaCo's problem options.
QP_VARIANTS: dict[str, dict[str, bool]] = {
    "as_run": {},
    "no_velocity_limits": {"velocity_limits": False},
    "no_joint_limits": {"joint_limits": False},
    "no_torque_limits": {"torque_limits": False},
    "no_limits": {"velocity_limits": False, "joint_limits": False, "torque_limits": False},
    "no_rewrite_equalities": {"rewrite_equalities": False},
    "no_sparsity": {"use_sparsity": False},
    "sparse_elimination": {"sparse_elimination": True},
}


def _ms(values: NDArray[np.float64] | list[float]) -> dict[str, float]:
    """Mean, median, 99th percentile and max of durations in seconds, in ms."""
    a = 1e3 * np.asarray(values, dtype=float)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return {"mean": math.nan, "median": math.nan, "p99": math.nan, "max": math.nan}
    return {
        "mean": float(a.mean()),
        "median": float(np.median(a)),
        "p99": float(np.percentile(a, 99)),
        "max": float(a.max()),
    }


def bench_ratios(figures: dict[str, Any]) -> dict[str, float]:
    """The ratios of a bench's figures (see :func:`run_bench` for the keys).

    - ``mujoco_tick_over_floor``: MuJoCo walk mean tick / native floor (goal <= 1.3);
    - ``kinematic_tick_over_placo_loop``: kinematic walk tick / PlaCo's loop (goal <= 2);
    - ``kinematic_tick_over_ik_solve``: kinematic walk tick / its IK QP solve (what
      the tick costs around its own native QP);
    - ``mujoco_real_time_factor``: simulated time per wall time (goal >= 2.5 idle);
    - ``mujoco_tick_median_over_floor_median``: median tick / (median ``mj_step`` +
      median QP solve), the comparison that holds on a loaded machine.
    """

    def ratio(a: Any, b: Any) -> float:
        if a is None or b is None or not (b > 0):
            return math.nan
        return float(a) / float(b)

    mj, kin = figures["mujoco_walk"], figures["kinematic_walk"]
    return {
        "mujoco_tick_over_floor": ratio(mj["tick_ms_mean"], mj["floor_ms"]),
        "kinematic_tick_over_placo_loop": ratio(kin["tick_ms_mean"], kin["placo_loop_tick_ms"]),
        "kinematic_tick_over_ik_solve": ratio(kin["tick_ms_mean"], kin.get("ik_solve_ms_mean")),
        "mujoco_real_time_factor": ratio(mj["dt_ms"], mj["tick_ms_mean"]),
        "mujoco_tick_median_over_floor_median": ratio(
            mj.get("tick_ms_median"), mj.get("floor_ms_median")
        ),
    }


def _tick_clock() -> tuple[list[float], Callable[[float, Any, Any], None]]:
    """Wall-clock stamps of the end of each tick (the loop's ``on_tick``)."""
    stamps: list[float] = []
    clock = time.perf_counter

    def on_tick(t: float, q: Any, truth: Any) -> None:
        stamps.append(clock())

    return stamps, on_tick


def _walk_scenario(reference: Any) -> Scenario:
    from udewalk.metrics.balance import BalanceCriteria

    return Scenario(
        duration=reference.t_end - reference.t_start,
        balance_from=reference.t_end,
        criteria=BalanceCriteria(),
        name="walk",
    )


def _tick_figures(
    result: Any, stamps: list[float], start: float, dt: float, excluded: dict[int, float]
) -> tuple[dict[str, Any], int]:
    """Tick figures; ``excluded``: seconds by tick that the bench itself spent in the
    controller's share (:class:`QpVariants`), taken out of the tick and the controller."""
    n = result.recorder.n
    extra = np.zeros(n)
    for k, seconds in excluded.items():
        if k < n:
            extra[k] += seconds
    ticks = np.diff(np.concatenate([[start], np.asarray(stamps)]))[:n] - extra
    ctrl = _ms(result.recorder.ctrl_time[:n] - extra)
    whole = _ms(ticks)
    wall = result.wall - float(extra.sum())
    return {
        "ticks": n,
        "dt_ms": 1e3 * dt,
        "tick_ms_mean": 1e3 * wall / n if n else math.nan,
        "tick_ms_median": whole["median"],
        "tick_ms_p99": whole["p99"],
        "tick_ms_max": whole["max"],
        "controller_tick_ms_mean": ctrl["mean"],
        "controller_tick_ms_p99": ctrl["p99"],
        "controller_tick_ms_max": ctrl["max"],
        "plant_tick_ms_mean": _ms(result.recorder.plant_time[:n])["mean"],
    }, n


def _timed_walk(
    robot: str,
    steps: int,
    step_length: float | None,
    plant_kind: str,
    timer: CallTimer | None = None,
    qp_variants: Callable[[Any], QpVariants] | None = None,
) -> tuple[dict[str, Any], Any, Any]:
    """Build (timed: ``startup_s``) and run one walk, timing each tick; the figures,
    the prepared walk and the plant (``qp_variants``: made from the controller, sampled
    during the run, its figures in ``qp_variants``)."""
    from udewalk.experiments.walk import WalkConfig, prepare_walk

    start = time.perf_counter()
    config = WalkConfig(robot=robot, steps=steps, step_length=step_length, plant=plant_kind)
    prepared = prepare_walk(config)
    plant: Any = prepared.make_plant()
    startup = time.perf_counter() - start
    stamps, on_tick = _tick_clock()
    variants = None if qp_variants is None else qp_variants(prepared.controller)
    with contextlib.ExitStack() as active:
        if timer is not None:
            active.enter_context(timer.active())
        if variants is not None:
            active.enter_context(variants.active())
        t0 = time.perf_counter()
        result = run(
            prepared.controller, plant, _walk_scenario(prepared.reference), on_tick=on_tick
        )
    excluded = {} if variants is None else variants.excluded
    out, _ = _tick_figures(result, stamps, t0, plant.dt, excluded)
    if variants is not None:
        out["qp_variants"] = variants.figures()
    out["outcome"] = result.outcome
    out["startup_s"] = startup
    out["real_time_factor"] = out["dt_ms"] / out["tick_ms_mean"]
    return out, prepared, plant


def bench_mujoco_walk(robot: str, steps: int, step_length: float | None) -> dict[str, Any]:
    """The MuJoCo walk: start-up, whole tick, controller tick, native floor, settings."""
    import mujoco
    import placo

    step_names = ("mj_step", "mj_step1", "mj_step2")
    timer = CallTimer(*[(mujoco, n) for n in step_names], (placo.DynamicsSolver, "solve"))
    snapshots: list[tuple[NDArray[np.float64], ...]] = []

    def snapshot(name: str, args: tuple[Any, ...]) -> None:
        # Every 20th simulator step: the state it starts from (to replay settings).
        if name in ("mj_step", "mj_step2") and len(timer.durations[name]) % 20 == 0:
            d = args[1]
            snapshots.append(
                tuple(
                    getattr(d, f).copy()
                    for f in ("qpos", "qvel", "ctrl", "xfrc_applied", "qacc_warmstart")
                )
            )

    timer.on_call = snapshot
    solve = placo.DynamicsSolver.solve  # unwrapped: the variants are not the walk's floor

    def variants(controller: Any) -> QpVariants:
        return QpVariants(controller.inverse_dynamics, solve)

    out, _, plant = _timed_walk(robot, steps, step_length, "mujoco", timer, variants)
    n = out["ticks"]
    timer.on_call = None
    sim = timer.total(*step_names)
    qp = timer.total("solve")
    out.update(
        {
            "sim_step_ms_mean": 1e3 * sim / n,
            "qp_solve_ms_mean": 1e3 * qp / n,
            "qp_solve_ms_median": _ms(timer.durations["solve"])["median"],
            "qp_solve_ms_p99": _ms(timer.durations["solve"])["p99"],
            "floor_ms": 1e3 * (sim + qp) / n,
        }
    )
    # Medians: robust to a loaded machine (the means carry every preemption).
    steps_ms = [_ms(timer.durations[name])["median"] for name in step_names]
    out["sim_step_ms_median"] = next((m for m in steps_ms if math.isfinite(m)), math.nan)
    out["floor_ms_median"] = out["sim_step_ms_median"] + out["qp_solve_ms_median"]
    out["mujoco_settings"] = _settings_costs(mujoco, plant, snapshots)
    capacity = int(RECORD_SECONDS / plant.dt) + 1
    out["recorder_mb_60s"] = _recorder_mb(capacity, plant.pin_model.nq, plant.nu)
    return out


def _settings_costs(mujoco: Any, plant: Any, snapshots: list[Any]) -> dict[str, float]:
    """Median ``mj_step`` [ms] replayed from the walk's states under other settings.

    Each state is stepped once from its own warm start, with the settings of
    the run (``as_run``) and with one or two changed; the accuracy of a changed
    setting is not judged here.
    """
    base = plant.model
    variants: dict[str, Any] = {"as_run": base}
    m = copy.copy(base)
    m.opt.noslip_iterations = 0
    variants["noslip_off"] = m
    m = copy.copy(base)
    m.opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    variants["elliptic_cone"] = m
    m = copy.copy(base)
    m.opt.solver = mujoco.mjtSolver.mjSOL_CG
    variants["cg_solver"] = m
    m = copy.copy(base)
    m.opt.noslip_iterations = 0
    m.opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    variants["noslip_off_elliptic"] = m
    # Robot geoms that touch the floor only (MujocoPlantOptions.self_collisions=False).
    m = copy.copy(base)
    robot = np.arange(m.ngeom) != plant._floor_geom
    m.geom_contype[robot] = 0
    m.geom_conaffinity[robot] = 1  # the floor's bit
    variants["no_self_collisions"] = m
    out: dict[str, float] = {}
    for name, model in variants.items():
        d = mujoco.MjData(model)
        samples = []
        for qpos, qvel, ctrl, xfrc, warmstart in snapshots:
            d.qpos[:], d.qvel[:], d.ctrl[:] = qpos, qvel, ctrl
            d.xfrc_applied[:], d.qacc_warmstart[:] = xfrc, warmstart  # as in the run
            start = time.perf_counter()
            mujoco.mj_step(model, d)
            samples.append(time.perf_counter() - start)
        out[f"{name}_mj_step_ms_median"] = _ms(samples)["median"]
    out["noslip_iterations"] = int(base.opt.noslip_iterations)
    out["states_replayed"] = len(snapshots)
    return out


def _recorder_mb(capacity: int, nq: int, nu: int) -> float:
    recorder = Recorder(capacity, nq, nu)
    # The arrays that own their memory (a column of a block is a view of it).
    arrays = [a for a in vars(recorder).values() if isinstance(a, np.ndarray) and a.base is None]
    return sum(a.nbytes for a in arrays) / 2**20


def bench_kinematic_walk(robot: str, steps: int, step_length: float | None) -> dict[str, Any]:
    """The kinematic walk's ticks, its IK solves (PlaCo's ``KinematicsSolver.solve``,
    timed by wrapping it in that run: the native floor of the IK), and PlaCo's own
    walk loop on the same plan and rate."""
    import placo

    timer = CallTimer((placo.KinematicsSolver, "solve"))
    out, prepared, _ = _timed_walk(robot, steps, step_length, "lipm", timer)
    solves = timer.durations["solve"]
    out["ik_solve_ms_mean"] = 1e3 * timer.total("solve") / max(out["ticks"], 1)
    out["ik_solve_ms_median"] = _ms(solves)["median"]
    out["placo_loop_tick_ms"] = placo_walk_loop_ms(prepared.robot, prepared.controller)
    return out


def placo_walk_loop_ms(robot: Any, controller: Any) -> float:
    """Mean tick [ms] of PlaCo's own walk loop over the controller's plan.

    A fresh PlaCo robot at the plan's start pose, ``KinematicsSolver`` with
    ``WalkTasks``, each tick: ``update_tasks_from_trajectory``, ``solve(True)``,
    ``update_kinematics`` (PlaCo's ``walk.py`` example), at ``controller.dt``.
    """
    import placo

    reference = controller.reference
    placo_robot = robot.make_placo_robot()
    placo_robot.state.q = controller.configuration_map.q_to_placo(controller.initial_q)
    placo_robot.update_kinematics()
    solver = placo.KinematicsSolver(placo_robot)
    solver.mask_fbase(False)
    solver.enable_velocity_limits(True)
    solver.dt = controller.dt
    tasks = placo.WalkTasks()
    tasks.initialize_tasks(solver, placo_robot)
    dt = controller.dt
    t_start, t_end = float(reference.t_start), float(reference.t_end)
    n = int((t_end - t_start) / dt)
    start = time.perf_counter()
    for k in range(n):
        t = t_start + k * dt
        tasks.update_tasks_from_trajectory(reference.trajectory_at(t), t)  # its window's
        solver.solve(True)
        placo_robot.update_kinematics()
    return 1e3 * (time.perf_counter() - start) / max(n, 1)


def import_seconds() -> float:
    """Wall time of ``import udewalk.experiments.walk`` in a fresh interpreter [s]."""
    code = (
        "import time; t = time.perf_counter(); import udewalk.experiments.walk; "
        "print(time.perf_counter() - t)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    return float(out.stdout.strip().splitlines()[-1])


def run_bench(
    robot: str = "talos", *, steps: int = 10, step_length: float | None = 0.15
) -> dict[str, Any]:
    """Time the MuJoCo and kinematic walks of ``robot`` (see the module docstring).

    Returns:
        ``mujoco_walk`` (``tick_ms_mean``, ``tick_ms_p99``, ``floor_ms``,
        ``real_time_factor``, the controller's ``controller_tick_ms_p99`` and
        ``_max``, the native calls, ``mujoco_settings``), ``kinematic_walk``
        (``tick_ms_mean``, ``placo_loop_tick_ms``, ``ik_solve_ms_mean``), ``startup_s`` (the MuJoCo
        walk's, the first in the process), ``import_s``, ``peak_rss_mb``,
        ``recorder_mb_60s``, ``ratios`` (:func:`bench_ratios`) and ``machine``
        (cores, load averages before and after).
    """
    load_before = os.getloadavg()
    imports = import_seconds()
    mj = bench_mujoco_walk(robot, steps, step_length)
    kin = bench_kinematic_walk(robot, steps, step_length)
    figures: dict[str, Any] = {
        "robot": robot,
        "steps": steps,
        "step_length_m": step_length,
        "mujoco_walk": mj,
        "kinematic_walk": kin,
        "startup_s": mj["startup_s"],
        "import_s": imports,
        "recorder_mb_60s": mj.pop("recorder_mb_60s"),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }
    figures["ratios"] = bench_ratios(figures)
    figures["machine"] = {
        "cpus": os.cpu_count(),
        "load_before": list(load_before),
        "load_after": list(os.getloadavg()),
    }
    return figures
