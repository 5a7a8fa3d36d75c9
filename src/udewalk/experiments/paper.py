"""Section 5 of the paper: the SFC and UDE+SFC on the 3D-LIPM, and Table 2.

The paper leaves three things open, and a *reading* fixes them:

- how the gains follow from the settling time (we use the 2 % rule
  ``omega_n = 4 / (zeta t_s)``, :meth:`FeedbackGains.from_settling_time`);
- the feed-forward term of eq. (8), printed as the reference *velocity* while
  eq. (24) uses the reference *acceleration*;
- the integration constant of eq. (20), which as printed starts the estimate
  at ``d_hat(0) = x'(0) / tau`` instead of at rest.

``READINGS["table2"]`` reproduces Table 2; ``READINGS["literal"]`` takes the
text as printed. Why the first one needs a settling time of 0.05 s where
Table 1 says 0.01 s is explained in the README.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from udewalk._validation import finite_array, positive
from udewalk.control.axis_controller import AxisController, Feedforward
from udewalk.control.gains import FeedbackGains
from udewalk.control.sfc import SfcAxis
from udewalk.control.ude_sfc import UdeSfcAxis
from udewalk.errors import InvalidParameterError
from udewalk.model.lipm_parameters import LipmParameters
from udewalk.simulation.discrete_closed_loop import DiscreteClosedLoop
from udewalk.simulation.disturbance import SinusoidalDisturbance
from udewalk.simulation.exact_closed_loop import ExactClosedLoop
from udewalk.simulation.trajectory import AxisTrajectory

#: Table 2 of the paper: e_RMS [m] per design and axis.
PAPER_TABLE2: dict[str, dict[str, float]] = {
    "sfc": {"x": 0.0227, "y": 0.0188},
    "ude_sfc": {"x": 0.0004, "y": 0.0011},
}
DESIGNS = ("sfc", "ude_sfc")
AXES = ("x", "y")

EstimatorStart = Literal["at-rest", "eq20"]


@dataclass(frozen=True)
class PaperReading:
    """How the open parts of the paper's computation are read.

    Attributes:
        name: Short name (CLI ``--reading``).
        settling_time: Settling time the gains are computed from [s].
        feedforward: Feed-forward term of eq. (8).
        estimator_start: ``"at-rest"`` starts the UDE at ``d_hat = 0``; ``"eq20"``
            takes eq. (20) with a zero integration constant, ``d_hat(0) = x'(0) / tau``.
        description: One line for people.
    """

    name: str
    settling_time: float
    feedforward: Feedforward
    estimator_start: EstimatorStart
    description: str

    def __post_init__(self) -> None:
        positive("settling_time", self.settling_time)
        if self.feedforward not in ("acceleration", "velocity"):
            raise InvalidParameterError(
                "feedforward", self.feedforward, "must be 'acceleration' or 'velocity'"
            )
        if self.estimator_start not in ("at-rest", "eq20"):
            raise InvalidParameterError(
                "estimator_start", self.estimator_start, "must be 'at-rest' or 'eq20'"
            )


READINGS: dict[str, PaperReading] = {
    "table2": PaperReading(
        name="table2",
        settling_time=0.05,
        feedforward="acceleration",
        estimator_start="at-rest",
        description=(
            "t_s = 0.05 s (omega_n = 80 rad/s), feed-forward x*'' as in eq. (24), "
            "UDE filter at rest"
        ),
    ),
    "literal": PaperReading(
        name="literal",
        settling_time=0.01,
        feedforward="velocity",
        estimator_start="eq20",
        description=(
            "t_s = 0.01 s from Table 1 (omega_n = 400 rad/s), feed-forward x*' as "
            "printed in eq. (8), d_hat(0) = x'(0)/tau from eq. (20)"
        ),
    ),
}
DEFAULT_READING = "table2"


@dataclass(frozen=True)
class PaperScenario:
    """Section 5's simulation: Table 1 and the sinusoidal disturbances.

    Attributes:
        params: LIPM parameters (Table 1).
        damping_ratio: ``zeta_x = zeta_y`` (Table 1).
        filter_time_constant: ``tau_x = tau_y`` [s] (Table 1).
        initial_position: ``[x(0), y(0)]`` [m] (Table 1).
        initial_velocity: ``[x'(0), y'(0)]`` [m/s] (Table 1).
        disturbance_amplitude: 200 in ``d_x = 200 sin 4t``, ``d_y = 200 cos 4t`` [m/s^2].
        disturbance_frequency: 4 in the same [rad/s].
        n_samples: ``N`` of eq. (32).
        dt: Sample period [s].
    """

    params: LipmParameters = field(default_factory=LipmParameters)
    damping_ratio: float = 1.0
    filter_time_constant: float = 0.005
    initial_position: tuple[float, float] = (0.151, 0.05)
    initial_velocity: tuple[float, float] = (-0.467, 0.467)
    disturbance_amplitude: float = 200.0
    disturbance_frequency: float = 4.0
    n_samples: int = 500
    dt: float = 1e-3

    def __post_init__(self) -> None:
        positive("damping_ratio", self.damping_ratio)
        positive("filter_time_constant", self.filter_time_constant)
        finite_array("initial_position", self.initial_position, (2,))
        finite_array("initial_velocity", self.initial_velocity, (2,))
        positive("disturbance_frequency", self.disturbance_frequency)
        positive("dt", self.dt)
        if isinstance(self.n_samples, bool) or not isinstance(self.n_samples, int):
            raise InvalidParameterError("n_samples", self.n_samples, "must be an integer")
        if self.n_samples <= 0:
            raise InvalidParameterError("n_samples", self.n_samples, "must be > 0")

    def disturbance(self, axis: str) -> SinusoidalDisturbance:
        """``200 sin 4t`` on x, ``200 cos 4t`` on y."""
        if axis == "x":
            return SinusoidalDisturbance.sine(
                self.disturbance_amplitude, self.disturbance_frequency
            )
        return SinusoidalDisturbance.cosine(self.disturbance_amplitude, self.disturbance_frequency)

    @property
    def times(self) -> np.ndarray:
        """Sample times ``t_j = j dt``, ``j = 0 .. N-1`` [s]."""
        return np.arange(self.n_samples) * self.dt


@dataclass(frozen=True)
class PaperResult:
    """Trajectories of both designs on both axes, exact and sampled at 1/dt.

    Attributes:
        reading: The reading used.
        scenario: The scenario simulated.
        gains: Gains from the reading's settling time.
        exact: ``exact[design][axis]``: continuous-time closed loop, solved exactly.
        discrete: ``discrete[design][axis]``: the package's controllers at ``dt``.
    """

    reading: PaperReading
    scenario: PaperScenario
    gains: FeedbackGains
    exact: dict[str, dict[str, AxisTrajectory]]
    discrete: dict[str, dict[str, AxisTrajectory]]

    def table2(self, which: str = "exact") -> dict[str, dict[str, float]]:
        """e_RMS [m] per design and axis (eq. (32)) of ``"exact"`` or ``"discrete"``."""
        runs = self.exact if which == "exact" else self.discrete
        return {d: {a: runs[d][a].rms_error() for a in AXES} for d in DESIGNS}

    def relative_difference(self, which: str = "exact") -> dict[str, dict[str, float]]:
        """``(ours - paper) / paper`` per design and axis."""
        table = self.table2(which)
        return {
            d: {a: (table[d][a] - PAPER_TABLE2[d][a]) / PAPER_TABLE2[d][a] for a in AXES}
            for d in DESIGNS
        }

    def discrete_vs_exact(self) -> dict[str, float]:
        """Largest difference between the 1 kHz loop and the exact one."""
        pos = max(
            float(np.max(np.abs(self.exact[d][a].x - self.discrete[d][a].x)))
            for d in DESIGNS
            for a in AXES
        )
        rms = max(
            abs(self.exact[d][a].rms_error() - self.discrete[d][a].rms_error())
            / self.exact[d][a].rms_error()
            for d in DESIGNS
            for a in AXES
        )
        return {"max_position_difference_m": pos, "max_relative_rms_difference": rms}

    def to_json(self) -> dict[str, Any]:
        """The ``udewalk paper --json`` object."""
        return {
            "table2": self.table2("exact"),
            "paper": PAPER_TABLE2,
            "gains": {"k1": self.gains.k1, "k2": self.gains.k2},
            "tau": self.scenario.filter_time_constant,
            "reading": self.reading.name,
            "reading_description": self.reading.description,
            "relative_difference": self.relative_difference("exact"),
            "table2_discrete_1khz": self.table2("discrete"),
            "relative_difference_discrete_1khz": self.relative_difference("discrete"),
            "discrete_vs_exact": self.discrete_vs_exact(),
        }


def _axis_controller(
    design: str, gains: FeedbackGains, reading: PaperReading, scenario: PaperScenario, v0: float
) -> AxisController:
    if design == "sfc":
        return SfcAxis(gains, scenario.dt, reading.feedforward)
    return UdeSfcAxis(
        gains,
        scenario.filter_time_constant,
        scenario.dt,
        reading.feedforward,
        initial_estimate=_initial_estimate(reading, scenario, v0),
    )


def _initial_estimate(reading: PaperReading, scenario: PaperScenario, v0: float) -> float:
    return v0 / scenario.filter_time_constant if reading.estimator_start == "eq20" else 0.0


def reproduce(
    reading: str | PaperReading = DEFAULT_READING, scenario: PaperScenario | None = None
) -> PaperResult:
    """Simulate Section 5 under a reading.

    Args:
        reading: A name from :data:`READINGS` or a :class:`PaperReading`.
        scenario: The scenario (Section 5 and Table 1 by default).
    """
    if isinstance(reading, str):
        if reading not in READINGS:
            raise InvalidParameterError("reading", reading, f"must be one of {sorted(READINGS)}")
        reading = READINGS[reading]
    scenario = scenario if scenario is not None else PaperScenario()
    gains = FeedbackGains.from_settling_time(reading.settling_time, scenario.damping_ratio)
    exact: dict[str, dict[str, AxisTrajectory]] = {}
    discrete: dict[str, dict[str, AxisTrajectory]] = {}
    for design in DESIGNS:
        exact[design], discrete[design] = {}, {}
        loop = ExactClosedLoop(
            scenario.params,
            gains,
            estimator=design == "ude_sfc",
            filter_time_constant=scenario.filter_time_constant,
            feedforward=reading.feedforward,
        )
        for i, axis in enumerate(AXES):
            x0, v0 = scenario.initial_position[i], scenario.initial_velocity[i]
            d = scenario.disturbance(axis)
            d_hat0 = _initial_estimate(reading, scenario, v0) if design == "ude_sfc" else 0.0
            exact[design][axis] = loop.simulate(x0, v0, d, scenario.times, d_hat0)
            controller = _axis_controller(design, gains, reading, scenario, v0)
            discrete[design][axis] = DiscreteClosedLoop(scenario.params, controller).simulate(
                x0, v0, d, scenario.n_samples
            )
    return PaperResult(reading, scenario, gains, exact, discrete)
