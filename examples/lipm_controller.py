"""The paper's CoM controllers on their own: SFC and UDE+SFC on the exact 3D-LIPM.

The README's snippet made complete. Table 1's pendulum stands on a 10 cm foot
(the ZMP clamped to +-5 cm), its reference is the origin, and a constant push
``d`` [m/s^2] (the ``d`` of eq. (10)) acts from t = 0.5 s. The SFC settles at the
offset ``e = d / k1`` of eq. (9); the UDE+SFC estimates ``d`` and removes the
offset. The pendulum integrates exactly over each 1 ms tick with the ZMP held:
``c'' = omega^2 (c - p) + d``.

Run: ``python examples/lipm_controller.py``; it prints one line per controller.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from udewalk import ComController, LipmParameters

DT = 1e-3  # [s] control period
PUSH = np.array([0.0, 0.5])  # [m/s^2] the disturbance d, from t = 0.5 s
FOOT_HALF_WIDTH = 0.05  # [m]


def pendulum_step(
    c: NDArray[np.float64],
    v: NDArray[np.float64],
    zmp: NDArray[np.float64],
    d: NDArray[np.float64],
    omega: float,
    dt: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact LIPM motion over ``dt`` with the ZMP and d held: y = c - zmp + d / omega^2
    obeys y'' = omega^2 y."""
    y = c - zmp + d / omega**2
    ch, sh = math.cosh(omega * dt), math.sinh(omega * dt)
    return zmp - d / omega**2 + y * ch + v * sh / omega, y * omega * sh + v * ch


def simulate(kind: str, duration: float = 3.0) -> dict[str, Any]:
    params = LipmParameters()  # Table 1: 4.39964 kg, z_c = 0.35289 m
    ctrl = ComController.create(
        kind, params, settling_time=0.3, damping_ratio=1.0, filter_time_constant=0.005, dt=DT
    )
    c, v = np.zeros(2), np.zeros(2)  # CoM position [m] and velocity [m/s], world x-y
    zero = np.zeros(2)
    for k in range(int(round(duration / DT))):
        cmd = ctrl.step(c, v, p_ref=zero, v_ref=zero, a_ref=zero)
        zmp = np.clip(cmd.zmp, -FOOT_HALF_WIDTH, FOOT_HALF_WIDTH)  # the foot's edge
        # anti-windup: the acceleration the clamped ZMP really gives
        ctrl.report_applied(params.omega**2 * (c - zmp))
        d = PUSH if k * DT >= 0.5 else zero
        c, v = pendulum_step(c, v, zmp, d, params.omega, DT)
    return {"c": c, "d_hat": cmd.d_hat, "k1": ctrl.axes[1].gains.k1}


def main() -> None:
    for kind in ("sfc", "ude-sfc"):
        r = simulate(kind)
        expected = PUSH[1] / r["k1"]  # eq. (9)'s steady state under a constant d
        print(
            f"{kind}: final_offset_y_m={r['c'][1]:.6e} expected_sfc_offset_m={expected:.6e}"
            f" d_hat_y={r['d_hat'][1]:.6f} d_y={PUSH[1]:.6f}"
        )


if __name__ == "__main__":
    main()
