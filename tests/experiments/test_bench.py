"""``udewalk bench``: its ratios come from its own figures; its JSON has the agreed keys."""

from __future__ import annotations

import json
import math
import types

import numpy as np
import pytest

from udewalk.cli.bench import format_bench
from udewalk.experiments.bench import CallTimer, bench_ratios, run_bench
from udewalk.io import dumps_strict


def test_ratios_of_constructed_figures():
    figures = {
        "mujoco_walk": {"tick_ms_mean": 0.6, "floor_ms": 0.4, "dt_ms": 1.0},
        "kinematic_walk": {"tick_ms_mean": 0.09, "placo_loop_tick_ms": 0.03},
    }
    ratios = bench_ratios(figures)
    assert ratios["mujoco_tick_over_floor"] == pytest.approx(1.5)
    assert ratios["kinematic_tick_over_placo_loop"] == pytest.approx(3.0)
    assert ratios["mujoco_real_time_factor"] == pytest.approx(1.0 / 0.6)
    figures["mujoco_walk"]["floor_ms"] = 0.0
    figures["kinematic_walk"]["placo_loop_tick_ms"] = None
    ratios = bench_ratios(figures)
    assert math.isnan(ratios["mujoco_tick_over_floor"])
    assert math.isnan(ratios["kinematic_tick_over_placo_loop"])


def test_call_timer_times_every_call_and_restores():
    def double(x):
        return 2 * x

    ns = types.SimpleNamespace(f=double)
    seen = []
    timer = CallTimer((ns, "f"))
    timer.on_call = lambda name, args: seen.append((name, args))
    with pytest.raises(RuntimeError), timer.active():
        assert ns.f(3) == 6
        assert ns.f(4) == 8
        raise RuntimeError  # the original comes back also on an error
    assert ns.f is double
    assert len(timer.durations["f"]) == 2 and all(d >= 0.0 for d in timer.durations["f"])
    assert timer.total("f") == pytest.approx(sum(timer.durations["f"]))
    assert seen == [("f", (3,)), ("f", (4,))]


@pytest.mark.slow
def test_bench_schema_and_self_consistency():
    figures = run_bench("small_humanoid", steps=1, step_length=0.05)
    text = dumps_strict(figures)  # strict JSON (NaN would fail to parse back as a number)
    back = json.loads(text)
    mj, kin = back["mujoco_walk"], back["kinematic_walk"]
    for key in ("tick_ms_mean", "tick_ms_p99", "floor_ms", "real_time_factor"):
        assert mj[key] > 0.0
    for key in ("controller_tick_ms_p99", "controller_tick_ms_max"):
        assert mj[key] > 0.0
    assert kin["tick_ms_mean"] > 0.0 and kin["placo_loop_tick_ms"] > 0.0
    for key in ("startup_s", "peak_rss_mb", "recorder_mb_60s", "import_s"):
        assert back[key] > 0.0
    assert mj["outcome"] == "recovered" and kin["outcome"] == "recovered"
    # The floor is the sum of the two native calls timed in that run; the ratios
    # are the bench's own figures divided.
    assert mj["floor_ms"] == pytest.approx(mj["sim_step_ms_mean"] + mj["qp_solve_ms_mean"])
    assert mj["floor_ms"] < mj["tick_ms_mean"]  # the tick contains both calls
    assert mj["floor_ms_median"] == pytest.approx(
        mj["sim_step_ms_median"] + mj["qp_solve_ms_median"]
    )
    assert back["ratios"]["mujoco_tick_median_over_floor_median"] == pytest.approx(
        mj["tick_ms_median"] / mj["floor_ms_median"]
    )
    assert mj["controller_tick_ms_max"] >= mj["controller_tick_ms_p99"]
    assert mj["tick_ms_max"] >= mj["tick_ms_p99"] >= mj["tick_ms_median"]
    assert mj["real_time_factor"] == pytest.approx(mj["dt_ms"] / mj["tick_ms_mean"])
    assert back["ratios"] == pytest.approx(bench_ratios(back))
    assert back["ratios"]["mujoco_tick_over_floor"] == pytest.approx(
        mj["tick_ms_mean"] / mj["floor_ms"]
    )
    assert back["startup_s"] == mj["startup_s"]
    assert back["machine"]["cpus"] >= 1 and len(back["machine"]["load_before"]) == 3
    assert set(mj["mujoco_settings"]) >= {
        "as_run_mj_step_ms_median",
        "noslip_off_mj_step_ms_median",
    }
    assert "tick / floor" in format_bench(back)


def _short_walk(variants: bool) -> tuple[object, dict]:
    """The first 0.3 s of a small-humanoid MuJoCo walk, with or without QP variants."""
    import placo

    from udewalk.experiments.bench import QpVariants
    from udewalk.experiments.walk import WalkConfig, prepare_walk
    from udewalk.metrics.balance import BalanceCriteria
    from udewalk.runner.loop import run
    from udewalk.runner.scenario import Scenario

    prepared = prepare_walk(
        WalkConfig(robot="small_humanoid", steps=1, step_length=0.05, plant="mujoco")
    )
    plant = prepared.make_plant()
    sampler = QpVariants(prepared.controller.inverse_dynamics, placo.DynamicsSolver.solve, every=7)
    scenario = Scenario(duration=0.3, balance_from=None, criteria=BalanceCriteria(), name="walk")
    if variants:
        with sampler.active():
            result = run(prepared.controller, plant, scenario)
        # The controller's own methods are back.
        assert "_try_solve" not in vars(prepared.controller.inverse_dynamics)
    else:
        result = run(prepared.controller, plant, scenario)
    return result, sampler.figures()


@pytest.mark.slow
def test_qp_variants_leave_the_walk_unchanged():
    plain, _ = _short_walk(variants=False)
    sampled, figures = _short_walk(variants=True)
    a, b = plain.recorder.arrays(), sampled.recorder.arrays()
    assert plain.recorder.n == sampled.recorder.n > 250
    for key in ("q", "com", "tau", "d_hat", "contact_force"):
        assert np.array_equal(a[key], b[key]), key  # bit for bit
    assert figures["samples"] == plain.recorder.n // 7
    run_as = figures["as_run"]
    assert run_as["qdd_max_abs_diff"] == 0.0 and run_as["solve_ms_median"] > 0.0
    # Torque limits off drop two rows per actuated joint (nu = nv - 6).
    nu = plain.recorder.nu
    assert run_as["inequalities"] - figures["no_torque_limits"]["inequalities"] == 2 * nu
    assert figures["no_limits"]["inequalities"] < figures["no_torque_limits"]["inequalities"]
