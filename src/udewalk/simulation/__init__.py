"""Closed-loop simulations of the CoM controllers on the 3D-LIPM."""

from udewalk.simulation.discrete_closed_loop import DiscreteClosedLoop
from udewalk.simulation.disturbance import SinusoidalDisturbance
from udewalk.simulation.exact_closed_loop import ExactClosedLoop
from udewalk.simulation.trajectory import AxisTrajectory

__all__ = ["AxisTrajectory", "DiscreteClosedLoop", "ExactClosedLoop", "SinusoidalDisturbance"]
