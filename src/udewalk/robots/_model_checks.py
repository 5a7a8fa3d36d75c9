"""Checks of a loaded model against its URDF: every inertial kept, physical values only.

urdfdom (Pinocchio's URDF parser) drops an ``<inertial>`` it cannot read, e.g.
one whose origin is NaN, with a warning on stderr and nothing else; and it takes
a negative mass as given. These checks make both a :class:`RobotSpecError`.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

import numpy as np
import pinocchio as pin

from udewalk.errors import RobotSpecError

#: Relative tolerance of the mass comparison (URDF text against the model).
_MASS_RTOL = 1e-9
#: Relative tolerance of the CoM height of the spec against the one measured at q0.
COM_HEIGHT_RTOL = 0.02
_INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def check_inertials(urdf: Path, model: pin.Model, source: Path) -> None:
    """Refuse non-physical inertials and inertials missing from ``model``.

    Args:
        urdf: The URDF ``model`` was built from.
        model: The Pinocchio model.
        source: The user's URDF (named in the messages).

    Raises:
        RobotSpecError: A link's mass or inertia is negative or not finite, its
            origin not finite, or a body of the model lacks the mass of its links.
    """
    check_model_masses(model, urdf_masses(urdf, source), source)


def urdf_masses(urdf: Path, source: Path) -> dict[str, float]:
    """Mass [kg] of every link with an ``<inertial>``, each inertial checked first.

    Run it before Pinocchio loads the file: urdfdom's own complaints then never show.

    Raises:
        RobotSpecError: A link's mass or inertia is negative or not finite, or
            its origin not finite.
    """
    try:
        root = ET.parse(urdf).getroot()
    except (OSError, ET.ParseError) as exc:
        raise RobotSpecError(f"urdf: cannot read {urdf}: {exc}") from None
    masses: dict[str, float] = {}
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is not None:
            masses[str(link.get("name"))] = _check_inertial(inertial, link.get("name"), source)
    return masses


def check_model_masses(model: pin.Model, masses: dict[str, float], source: Path) -> None:
    """Refuse a model whose bodies lack the mass of their URDF links (``urdf_masses``).

    Raises:
        RobotSpecError: Naming the joint, its links and both masses.
    """
    # Pinocchio lumps links joined by fixed joints into one body per joint.
    expected: dict[int, float] = defaultdict(float)
    links_of: dict[int, list[str]] = defaultdict(list)
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.name in masses:
            expected[frame.parentJoint] += masses[frame.name]
            links_of[frame.parentJoint].append(frame.name)
    for joint, mass in expected.items():
        got = float(model.inertias[joint].mass)
        if not math.isclose(got, mass, rel_tol=_MASS_RTOL, abs_tol=1e-12):
            raise RobotSpecError(
                f"urdf: {source}: the model's body of joint {model.names[joint]!r} has "
                f"{got:.6g} kg but its links {links_of[joint]} have {mass:.6g} kg in the URDF: "
                "an <inertial> was dropped while loading (urdfdom ignores one it cannot read)"
            )
    total = float(pin.computeTotalMass(model))
    if not math.isclose(total, sum(masses.values()), rel_tol=_MASS_RTOL, abs_tol=1e-12):
        raise RobotSpecError(
            f"urdf: {source}: the model has {total:.6g} kg but the URDF's links have "
            f"{sum(masses.values()):.6g} kg"
        )


def check_com_height(spec_value: float, measured: float, where: str) -> None:
    """Refuse a spec ``com_height`` more than 2 % away from the CoM height at q0.

    Raises:
        RobotSpecError: Naming both values.
    """
    if not abs(spec_value - measured) <= COM_HEIGHT_RTOL * abs(measured):
        raise RobotSpecError(
            f"{where}walking.com_height = {spec_value:g} m, but the CoM of the model at the "
            f"initial posture is {measured:.4f} m above the soles (more than "
            f"{100 * COM_HEIGHT_RTOL:g} % apart): fix walking.com_height or initial_posture"
        )


def _check_inertial(inertial: ET.Element, link: str | None, source: Path) -> float:
    where = f"urdf: {source}: link {link!r}"
    mass_element = inertial.find("mass")
    mass = _number(mass_element.get("value") if mass_element is not None else None)
    if mass is None or mass < 0.0:
        text = None if mass_element is None else mass_element.get("value")
        raise RobotSpecError(f"{where}: mass {text!r} must be a finite number >= 0 [kg]")
    origin = inertial.find("origin")
    for attribute in ("xyz", "rpy"):
        text = "0 0 0" if origin is None else origin.get(attribute, "0 0 0")
        numbers = [_number(v) for v in text.split()]
        if len(numbers) != 3 or any(v is None for v in numbers):
            raise RobotSpecError(
                f"{where}: inertial origin {attribute}={text!r} must be 3 finite numbers"
            )
    element = inertial.find("inertia")
    texts = {k: (None if element is None else element.get(k, "0")) for k in _INERTIA}
    values = {k: _number(v) for k, v in texts.items()}
    bad = [f"{k}={texts[k]!r}" for k, v in values.items() if v is None]
    if bad:
        raise RobotSpecError(f"{where}: inertia {', '.join(bad)} must be finite [kg m^2]")
    v = {k: float(x) for k, x in values.items() if x is not None}
    tensor = np.array(
        [
            [v["ixx"], v["ixy"], v["ixz"]],
            [v["ixy"], v["iyy"], v["iyz"]],
            [v["ixz"], v["iyz"], v["izz"]],
        ]
    )
    lowest = float(np.linalg.eigvalsh(tensor)[0])
    scale = max(float(np.abs(tensor).max()), 1e-300)
    # Below 1e-12 * mass [kg m^2] (a 1 um radius of gyration) is zero: iCub's head has
    # ixz = 2.4e-35 and all else 0, whose eigenvalue -2.4e-35 is rounding, not physics.
    if min(v["ixx"], v["iyy"], v["izz"]) < 0.0 or lowest < -max(1e-9 * scale, 1e-12 * mass):
        raise RobotSpecError(
            f"{where}: inertia (ixx={v['ixx']:g}, iyy={v['iyy']:g}, izz={v['izz']:g}) has a "
            f"negative principal moment ({lowest:.3g} kg m^2)"
        )
    return float(mass)


def _number(text: str | None) -> float | None:
    """``float(text)`` if it is a finite number, else None."""
    if text is None:
        return None
    try:
        x = float(text)
    except ValueError:
        return None
    return x if math.isfinite(x) else None
