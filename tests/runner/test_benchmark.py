"""``udewalk bench``: its ratios come from its own figures; its JSON has the agreed keys."""

from __future__ import annotations

import json
import math
import types

import pytest

from udewalk.cli.bench import format_bench
from udewalk.io import dumps_strict
from udewalk.runner.benchmark import CallTimer, bench_ratios, run_bench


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
