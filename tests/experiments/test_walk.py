"""udewalk walk on the LIPM plant: UDE+SFC against SFC, outputs, failures, bad input."""

import json
import math

import numpy as np
import pytest

from udewalk.errors import InvalidParameterError
from udewalk.experiments.walk import WalkConfig, WalkProgress, run_walk
from udewalk.plants.push import Push

PUSH = Push(np.array([0.0, 30.0, 0.0]), start=3.0, duration=0.2)  # lateral, on Talos


def _reduced(controller: str, pushes=()):
    """Talos' reduced loop only (no IK): the CoM physics the comparison is about."""
    config = WalkConfig(
        robot="talos",
        controller=controller,
        steps=6,
        step_length=0.2,
        pushes=pushes,
        whole_body=False,
    )
    return run_walk(config)


@pytest.fixture(scope="module")
def comparison():
    return {
        (c, pushed): _reduced(c, (PUSH,) if pushed else ())
        for c in ("sfc", "ude-sfc")
        for pushed in (False, True)
    }


def _push_response(comparison, controller):
    """Lateral CoM error caused by the push: pushed minus unpushed run (the loop is
    linear while the ZMP clamp is inactive, so the difference is the push's response)."""
    pushed, free = comparison[(controller, True)], comparison[(controller, False)]
    assert pushed.summary["zmp_clamped_s"] == 0.0 and free.summary["zmp_clamped_s"] == 0.0
    err = lambda r: r.data["com"][:, 1] - r.data["com_ref"][:, 1]  # noqa: E731
    return pushed.data["t"], err(pushed) - err(free), pushed.summary


@pytest.mark.slow
def test_sfc_push_response_is_the_linear_prediction(comparison):
    """SFC: e'' + k2 e' + k1 e = d on a d = F/m pulse of duration T (critically
    damped): e(t) = d/k1 [s(t) - s(t - T)], s(t) = 1 - (1 + w t) exp(-w t)."""
    t, e, summary = _push_response(comparison, "sfc")
    k1, w = summary["k1"], math.sqrt(summary["k1"])
    d = PUSH.force_in_world[1] / summary["mass_kg"]
    s = lambda x: np.where(x > 0, 1 - (1 + w * x) * np.exp(-w * np.maximum(x, 0)), 0.0)  # noqa: E731
    tau = t - PUSH.start
    predicted = d / k1 * (s(tau) - s(tau - PUSH.duration))
    assert np.max(np.abs(e)) == pytest.approx(np.max(np.abs(predicted)), rel=0.02)
    assert np.max(np.abs(e - predicted)) < 0.02 * np.max(np.abs(predicted))


@pytest.mark.slow
def test_ude_sfc_keeps_the_com_ten_times_closer_than_sfc(comparison):
    """UDE+SFC: only the estimation error d - d_hat drives the tracking error. It
    is a pulse of area about d (tau + 2 dt) (the filter plus one tick of delay), so
    |e| <= d (tau + 2 dt) max(t exp(-w t)) = d (tau + 2 dt) / (e w). On Talos
    (w = 10 rad/s, tau = 5 ms) that is 0.085 mm against the SFC's 2.1 mm: the
    physics predicts a ratio near 0.04; the test asks for 0.1."""
    t, e_sfc, summary = _push_response(comparison, "sfc")
    _, e_ude, _ = _push_response(comparison, "ude-sfc")
    d = PUSH.force_in_world[1] / summary["mass_kg"]
    w, tau, dt = math.sqrt(summary["k1"]), summary["filter_time_constant_s"], summary["dt_s"]
    bound = d * (tau + 2 * dt) / (math.e * w)
    peak_ude, peak_sfc = np.max(np.abs(e_ude)), np.max(np.abs(e_sfc))
    assert peak_ude <= bound
    assert peak_ude >= 0.3 * bound  # the UDE's lag is real: not a free lunch
    assert peak_ude < 0.1 * peak_sfc
    ude = comparison[("ude-sfc", True)].summary
    sfc = comparison[("sfc", True)].summary
    assert ude["com_tracking_rms_m"] < 0.1 * sfc["com_tracking_rms_m"]


@pytest.mark.slow
def test_ude_estimate_follows_the_push(comparison):
    """d_hat settles on F/m within ten filter time constants. Its error is a decaying
    exponential after each edge of the push, one tick late: its square integrates to
    d^2 (2 dt + tau) over the two edges, against d^2 T for the SFC (d_hat = 0), so
    the RMS ratio is sqrt((2 dt + tau) / T) = 0.19."""
    result = comparison[("ude-sfc", True)]
    t, d, d_hat = result.data["t"], result.data["d"], result.data["d_hat"]
    d_push = PUSH.force_in_world[1] / result.summary["mass_kg"]
    settled = (t > PUSH.start + 10 * 0.005) & (t < PUSH.end)
    np.testing.assert_allclose(d[settled, 1], d_push)
    np.testing.assert_allclose(d_hat[settled, 1], d_push, rtol=1e-3)
    ratio = result.summary["d_hat_rms_error"] / comparison[("sfc", True)].summary["d_rms"]
    assert ratio == pytest.approx(math.sqrt((2 * 1e-3 + 0.005) / PUSH.duration), rel=0.15)


def test_outputs_are_written(tmp_path):
    config = WalkConfig(
        robot="small_humanoid", steps=6, pushes=(Push.parse("t=2.5,fy=2,duration=0.2"),)
    )
    result = run_walk(config, tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["outcome"] == "completed"
    for key in (
        "robot",
        "controller",
        "plant",
        "steps",
        "distance_m",
        "com_tracking_rms_m",
        "ik_com_error_max_m",
        "zmp_outside_support_s",
        "joint_position_violations",
        "joint_velocity_violations",
        "d_hat_rms_error",
        "wall_s",
        "ik_ms_median",
    ):
        assert summary[key] is not None, key
    data = np.load(tmp_path / "trajectory.npz")
    n = summary["ticks"]
    for key, width in (
        ("com", 3),
        ("com_ref", 3),
        ("zmp", 2),
        ("zmp_ref", 2),
        ("d", 2),
        ("d_hat", 2),
    ):
        assert data[key].shape == (n, width)
    assert data["q"].shape == (n, result.data["q"].shape[1]) and data["support"].shape == (n,)
    assert set(np.unique(data["support"])) == {0, 1, 2}  # the plan's phases
    # The measured contact (the plant's soles on the floor) went through both single
    # supports and ends in double support.
    contact = data["feet_in_contact"]
    assert contact.shape == (n, 2)
    assert np.any(contact[:, 0] & ~contact[:, 1]) and np.any(contact[:, 1] & ~contact[:, 0])
    assert contact[-1].tolist() == [True, True]
    assert data["footsteps"].shape == (8, 4, 4)
    for name in ("com.png", "zmp.png", "zmp_top.png", "disturbance.png", "replay.html"):
        assert (tmp_path / name).stat().st_size > 10_000, name


def test_interrupt_keeps_what_was_recorded(tmp_path):
    def interrupt(progress: WalkProgress) -> None:
        if progress.t >= 1.0:
            raise KeyboardInterrupt

    config = WalkConfig(robot="small_humanoid", steps=4, write_replay=False, write_plots=False)
    with pytest.raises(KeyboardInterrupt):
        run_walk(config, tmp_path, progress=interrupt)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["outcome"] == "interrupted"
    data = np.load(tmp_path / "trajectory.npz")
    assert len(data["t"]) == summary["ticks"] == 1001
    assert data["t"][-1] == pytest.approx(1.0)


def test_robot_failure_is_an_outcome_not_a_crash(tmp_path):
    """40 N on a 4.4 kg robot needs the ZMP 33 cm off the sole: the clamp saturates,
    the LIPM falls, and the IK can no longer follow its CoM."""
    config = WalkConfig(
        robot="small_humanoid",
        steps=6,
        pushes=(Push.parse("t=2.0,fy=40,duration=0.2"),),
        write_replay=False,
        write_plots=False,
    )
    result = run_walk(config, tmp_path)
    assert result.outcome == "ik_diverged"
    assert result.summary["failure"]["t"] > 2.0
    assert result.summary["zmp_clamped_s"] > 0.1
    assert json.loads((tmp_path / "summary.json").read_text())["outcome"] == "ik_diverged"


@pytest.mark.parametrize(
    ("changes", "name", "message"),
    [
        ({"robot": "asimo"}, "robot", "unknown robot; known robots"),
        ({"step_length": 0.25}, "step_length", "step-length limit of 0.1 m"),
        ({"steps": 0}, "steps", "positive integer"),
        ({"steps": -3}, "steps", "positive integer"),
        ({"pushes": (Push.parse("t=30,fy=2"),)}, "push[0]", "after the run ends"),
        ({"plant": "bullet"}, "plant", "must be one of"),
        ({"controller": "pid"}, "controller", "must be one of"),
    ],
)
def test_bad_input_names_the_parameter(changes, name, message):
    with pytest.raises(InvalidParameterError, match=message) as info:
        run_walk(WalkConfig(**{"robot": "small_humanoid", **changes}))
    assert info.value.name == name


def test_qp_failure_is_recorded(tmp_path, monkeypatch):
    from udewalk.errors import SolverError
    from udewalk.wholebody.ik import WalkIk

    step = WalkIk.step
    calls: dict[int, int] = {}  # per IK (the planner may run one of its own)

    def failing_step(self, targets):
        calls[id(self)] = calls.get(id(self), 0) + 1
        if calls[id(self)] > 1500:
            raise SolverError("IK QP failed: infeasible")
        return step(self, targets)

    monkeypatch.setattr(WalkIk, "step", failing_step)
    config = WalkConfig(robot="small_humanoid", steps=2, write_replay=False, write_plots=False)
    result = run_walk(config, tmp_path)
    assert result.outcome == "qp_failed"
    assert result.summary["ticks"] == 1500
    assert result.summary["failure"]["t"] == pytest.approx(1.5)
    assert np.load(tmp_path / "trajectory.npz")["q"].shape[0] == 1500
