"""Balance outcome criteria, each on constructed signals with a known answer."""

from __future__ import annotations

import math

import numpy as np
import pytest

from udewalk.errors import InvalidParameterError
from udewalk.metrics import (
    BalanceCriteria,
    BalanceSignals,
    BalanceWatch,
    FootTrack,
    balance_summary,
    check_static_contact,
    classify_balance,
    dcm_margin,
    foot_tracks,
)

DT = 0.01
H0 = 1.0  # initial base height [m]


def signals(
    duration: float,
    *,
    base_height: object = H0,
    base_tilt: object = 0.0,
    com_speed: object = 0.0,
    dcm: object = 0.05,
    non_foot: object = False,
) -> BalanceSignals:
    """Signals on t = 0, DT, ..., each a constant or a function of t."""
    t = np.arange(0.0, duration + DT / 2, DT)

    def arr(x: object) -> np.ndarray:
        return np.asarray(x(t) if callable(x) else np.full(len(t), x))

    return BalanceSignals(
        t, arr(base_height), arr(base_tilt), arr(com_speed), arr(dcm), arr(non_foot)
    )


def classify(s: BalanceSignals, t_push_end: float = 0.5, **criteria: float) -> object:
    return classify_balance(s, t_push_end, BalanceCriteria(**criteria), initial_base_height=H0)


def test_balanced_throughout_recovers_one_hold_time_after_the_push_end() -> None:
    out = classify(signals(3.0), t_push_end=0.5)
    assert out.outcome == "recovered"
    assert out.time_to_settle == pytest.approx(0.0)
    assert out.t_decided == pytest.approx(1.5)


def test_slow_drift_with_the_capture_point_leaving_the_polygon_is_not_recovered() -> None:
    # CoM drifting at 0.04 m/s (under com_speed_max), the DCM margin shrinking from
    # 20 mm and leaving the polygon at t = 0.8 s, before a 1 s hold completes.
    def margin(t: np.ndarray) -> np.ndarray:
        return 0.02 - 0.025 * t

    slow_fall = signals(7.0, com_speed=0.04, dcm=margin)
    out = classify(slow_fall, t_push_end=0.0)
    assert out.outcome == "not_settled"
    assert out.time_to_settle is None and out.settled_at is None
    # The same drift with the capture point kept inside would be recovered.
    assert classify(signals(7.0, com_speed=0.04), t_push_end=0.0).outcome == "recovered"


def test_com_speed_above_the_threshold_is_not_balanced() -> None:
    assert classify(signals(7.0, com_speed=0.06)).outcome == "not_settled"


def test_nan_capture_point_margin_is_not_balanced() -> None:
    assert classify(signals(7.0, dcm=math.nan)).outcome == "not_settled"


def test_base_tilting_slowly_past_the_fall_tilt_falls() -> None:
    # Tilted past base_tilt_max from the start, never balanced; 0.8 rad at t = 5.5 s.
    tilting = signals(8.0, base_tilt=lambda t: 0.25 + 0.1 * t)
    out = classify(tilting, t_push_end=0.0, horizon=7.0)
    assert out.outcome == "fell"
    assert out.fall_time == pytest.approx(5.51, abs=0.011)
    assert "tilt" in out.fall_reason
    # Held at 0.25 rad (above base_tilt_max = 0.2, below the fall tilt): never balanced.
    assert classify(signals(7.0, base_tilt=0.25)).outcome == "not_settled"


def test_settled_only_0p9_s_before_the_horizon_is_not_settled() -> None:
    push_end, horizon = 1.0, 5.0
    late = signals(8.0, com_speed=lambda t: np.where(t < push_end + horizon - 0.9, 0.2, 0.0))
    assert classify(late, t_push_end=push_end, horizon=horizon).outcome == "not_settled"
    early = signals(8.0, com_speed=lambda t: np.where(t < push_end + horizon - 1.1, 0.2, 0.0))
    out = classify(early, t_push_end=push_end, horizon=horizon)
    assert out.outcome == "recovered"
    assert out.time_to_settle == pytest.approx(horizon - 1.1, abs=DT + 1e-9)
    # the held balance starts when the CoM speed drops to 0, whatever the watch started from
    assert out.settled_at == pytest.approx(push_end + horizon - 1.1, abs=DT + 1e-9)


def test_a_non_foot_contact_falls_at_once() -> None:
    touch = signals(3.0, non_foot=lambda t: np.abs(t - 1.2) < DT / 2)
    out = classify(touch, t_push_end=0.5)
    assert out.outcome == "fell"
    assert out.fall_time == pytest.approx(1.2)
    assert "other than the soles" in out.fall_reason


def test_base_dropping_below_the_height_ratio_falls() -> None:
    sinking = signals(3.0, base_height=lambda t: H0 - 0.2 * t)  # 0.6 H0 at t = 2 s
    out = classify(sinking, t_push_end=0.0, hold_time=2.5, horizon=3.0)
    assert out.outcome == "fell"
    assert out.fall_time == pytest.approx(2.01, abs=0.011)
    assert "height" in out.fall_reason


def test_a_recording_shorter_than_the_decision_is_not_settled() -> None:
    out = classify(signals(1.0), t_push_end=0.5)
    assert out.outcome == "not_settled"
    assert out.t_decided == pytest.approx(1.0)


def test_watch_decides_online_like_classify_and_keeps_its_decision() -> None:
    s = signals(3.0, com_speed=lambda t: np.where(t < 1.0, 0.3, 0.0))
    watch = BalanceWatch(BalanceCriteria(), 0.5, initial_base_height=H0)
    decided_at = None
    for i, t in enumerate(s.t):
        result = watch.update(t, H0, 0.0, float(s.com_speed[i]), 0.05, False)
        if result is not None:
            decided_at = float(t)
            break
    assert result == "recovered"
    assert decided_at == pytest.approx(2.0)
    assert watch.update(10.0, 0.0, 2.0, 1.0, -1.0, True) == "recovered"
    assert watch.outcome == classify(s, t_push_end=0.5)


def test_criteria_validation() -> None:
    with pytest.raises(InvalidParameterError, match="fall_base_tilt"):
        BalanceCriteria(base_tilt_max=0.9, fall_base_tilt=0.8)
    with pytest.raises(InvalidParameterError, match="horizon"):
        BalanceCriteria(horizon=0.5)
    with pytest.raises(InvalidParameterError, match="fall_base_height_ratio"):
        BalanceCriteria(fall_base_height_ratio=1.2)


def sole(x: float, y: float, z: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def test_dcm_margin_inside_and_outside_one_sole() -> None:
    # Sole x in [-0.1, 0.1], y in [-0.05, 0.05]; omega = sqrt(g / 0.8).
    omega = math.sqrt(9.81 / 0.8)
    inside = dcm_margin([0, 0, 0.8], [0.3, 0, 0], [sole(0, 0)], 0.2, 0.1)
    assert inside == pytest.approx(min(0.1 - 0.3 / omega, 0.05), abs=1e-12)
    outside = dcm_margin([0, 0, 0.8], [0.5, 0.5, 0], [sole(0, 0)], 0.2, 0.1, omega=omega)
    xi = 0.5 / omega
    assert outside == pytest.approx(-math.hypot(xi - 0.1, xi - 0.05), abs=1e-12)
    assert math.isnan(dcm_margin([0, 0, 0.8], [0, 0, 0], [], 0.2, 0.1))


def test_dcm_margin_uses_the_hull_of_both_soles() -> None:
    # Feet at y = +-0.1: the hull spans y in [-0.15, 0.15]; a capture point at y = 0.12
    # is inside it (30 mm margin), outside the left sole alone (it spans [0.05, 0.15]).
    v = [0.0, 0.12 * math.sqrt(9.81 / 0.8), 0.0]
    both = dcm_margin([0, 0, 0.8], v, [sole(0, 0.1), sole(0, -0.1)], 0.2, 0.1)
    assert both == pytest.approx(0.03, abs=1e-9)
    right = dcm_margin([0, 0, 0.8], v, [sole(0, -0.1)], 0.2, 0.1)
    assert right == pytest.approx(-(0.12 - (-0.05)), abs=1e-9)


def test_static_contact_forces_sum_to_the_weight_under_the_com() -> None:
    m, g = 30.0, 9.81
    com = np.array([[0.02, 0.0, 0.6]])
    # Left foot at y = 0.1 carries 40 %, right foot at y = -0.1 60 %: the combined CoP
    # is at y = 0.4 * 0.1 - 0.6 * 0.1 = -0.02.
    forces = [np.array([[0, 0, 0.4 * m * g]]), np.array([[0, 0, 0.6 * m * g]])]
    cops = [np.array([[0.02, 0.1, 0.0]]), np.array([[0.02, -0.1, 0.0]])]
    off = check_static_contact(m, com, forces, cops)
    assert off.cop_offset == pytest.approx(0.02, abs=1e-12)
    assert off.force_error_ratio == pytest.approx(0.0, abs=1e-12)
    assert not off.ok
    on = check_static_contact(m, [[0.02, -0.02, 0.6]], forces, cops)
    assert on.ok
    light = check_static_contact(m, [[0.02, -0.02, 0.6]], [f * 0.9 for f in forces], cops)
    assert light.force_error_ratio == pytest.approx(0.1, abs=1e-12)
    assert not light.ok


def test_foot_slip_is_measured_within_each_contact_interval() -> None:
    n = 6
    T = np.stack([sole(0.0, 0.0)] * n)
    T[1, 0, 3] = 0.01  # slides 10 mm while loaded
    T[2, 0, 3] = 0.3  # swing (not in contact)
    T[3:, 0, 3] = [0.4, 0.43, 0.42]  # touchdown at 0.4, slides 30 mm
    track = FootTrack(T, np.array([True, True, False, True, True, True]))
    assert track.max_slip() == pytest.approx(0.03, abs=1e-12)


def test_balance_summary_on_constructed_arrays() -> None:
    n = 4
    tilt_angle = 0.1
    T = np.stack([sole(0.0, 0.1)] * n)
    c, s = math.cos(tilt_angle), math.sin(tilt_angle)
    T[2, :3, :3] = [[c, 0, s], [0, 1, 0], [-s, 0, c]]  # pitched 0.1 rad while loaded
    m, g = 20.0, 9.81
    force = np.tile([0.0, 0.0, m * g / 2], (n, 1))
    left = FootTrack(T, np.ones(n, bool), force, np.tile([0.0, 0.1, 0.0], (n, 1)))
    right = FootTrack(T.copy(), np.ones(n, bool), force, np.tile([0.0, -0.1, 0.0], (n, 1)))
    com = np.array([[0, 0, 0.6], [0, 0, 0.58], [0, 0, 0.55], [0, 0, 0.57]])
    out = balance_summary(
        base_tilt=[0.0, 0.05, 0.3, 0.1],
        p_world_com=com,
        feet={"left": left, "right": right},
        min_leg_distance=[0.1, 0.04, 0.06, 0.08],
        mass=m,
    )
    assert out["max_base_tilt_rad"] == pytest.approx(0.3)
    assert out["max_com_drop_m"] == pytest.approx(0.05)
    assert out["max_foot_tilt_rad"] == pytest.approx(tilt_angle, abs=1e-9)
    assert out["max_foot_slip_m"] == pytest.approx(0.0)
    assert out["min_leg_distance_m"] == pytest.approx(0.04)
    assert out["rest_contact_ok"] is True
    assert out["rest_force_error_ratio"] == pytest.approx(0.0, abs=1e-12)


def test_foot_tracks_split_recorded_soles_by_side() -> None:
    n = 5
    T = np.stack([np.stack([sole(0.0, 0.1), sole(0.0, -0.1)])] * n)  # (n, 2, 4, 4)
    T[1:, 1, 0, 3] = [0.005, 0.012, 0.3, 0.31]  # right: slides 12 mm, lifts, lands
    contact = np.ones((n, 2), dtype=bool)
    contact[3, 1] = False
    tracks = foot_tracks(T, contact)
    assert list(tracks) == ["left", "right"]
    assert tracks["left"].max_slip() == pytest.approx(0.0, abs=1e-15)
    assert tracks["right"].max_slip() == pytest.approx(0.012, abs=1e-12)
    summary = balance_summary(base_tilt=np.zeros(n), p_world_com=np.zeros((n, 3)), feet=tracks)
    assert summary["max_foot_slip_m"] == pytest.approx(0.012, abs=1e-12)
    with pytest.raises(InvalidParameterError, match="feet_in_contact"):
        foot_tracks(T, contact[:, :1])


def test_soles_dcm_margin_is_dcm_margin_bit_for_bit():
    """The run loop's margin (rectangles checked once) against dcm_margin's, on random
    sole frames, one or both soles, capture points inside and outside."""
    import math as _math

    from udewalk.metrics.balance import dcm_margin, soles_dcm_margin
    from udewalk.planning.support_polygon import SoleRectangles

    rng = np.random.default_rng(3)
    lengths, widths = [0.22, 0.21], [0.13, 0.12]
    offsets = [(0.005, 0.0), (-0.004, 0.002)]
    rectangles = SoleRectangles(lengths, widths, offsets)
    outside = 0
    for i in range(600):
        T = np.zeros((2, 4, 4))
        T[:, 3, 3] = 1.0
        for k in range(2):
            yaw = rng.normal(0.0, 0.3)
            c, s = _math.cos(yaw), _math.sin(yaw)
            T[k, :3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
            y = (0.09 if k == 0 else -0.09) + rng.normal(0.0, 0.02)
            T[k, :3, 3] = [rng.normal(0.0, 0.2), y, rng.normal(0.0, 1e-3)]
        com = np.array([rng.normal(0.0, 0.1), rng.normal(0.0, 0.1), 0.9])
        v = rng.normal(0.0, 0.5, 3)
        contact = [[0], [1], [0, 1]][i % 3]
        expected = dcm_margin(
            com,
            v,
            [T[k] for k in contact],
            [lengths[k] for k in contact],
            [widths[k] for k in contact],
            offset=[offsets[k] for k in contact],
        )
        got = soles_dcm_margin(rectangles, com, v, T, contact)
        assert got == expected, (i, got, expected)
        outside += expected < 0.0
    assert 50 < outside < 550  # both branches ran
    assert _math.isnan(soles_dcm_margin(rectangles, com, v, T, []))
