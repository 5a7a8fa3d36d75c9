"""A small constructed biped URDF for the onboarding tests (boxes; one link's collision
may be a mesh file; inertias and joint origins replaceable)."""

from __future__ import annotations

from pathlib import Path

GOOD_INERTIA = 'ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005"'


def _link(name: str, mass: float, inertia: str, collision: str) -> str:
    return f"""
  <link name="{name}">
    <inertial><mass value="{mass}"/><origin xyz="0 0 0" rpy="0 0 0"/>
      <inertia {inertia}/></inertial>
    <collision>{collision}</collision>
  </link>"""


def _joint(
    name: str,
    parent: str,
    child: str,
    xyz: str,
    rpy: str = "0 0 0",
    lower: float = -1.5,
    upper: float = 1.5,
    effort: float = 60.0,
    axis: str = "0 1 0",
    velocity: float = 10.0,
) -> str:
    return f"""
  <joint name="{name}" type="revolute">
    <parent link="{parent}"/><child link="{child}"/>
    <origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>
    <limit lower="{lower}" upper="{upper}" effort="{effort}" velocity="{velocity}"/>
  </joint>"""


def biped_urdf(
    folder: Path,
    *,
    pelvis_collision: str = '<geometry><box size="0.2 0.25 0.1"/></geometry>',
    thigh_inertia: str = GOOD_INERTIA,
    left_ankle_rpy: str = "0 0 0",
    right_ankle_rpy: str = "0 0 0",
    knee_effort: float = 60.0,
    ankle_axis: str = "0 1 0",
    virtual_hip_roll: bool = False,
    foot_names: tuple[str, str] = ("l_foot", "r_foot"),
    velocity_limit: float = 10.0,
    right_foot_box: tuple[float, float] = (0.2, 0.1),
) -> Path:
    """Write ``biped.urdf`` in ``folder``: a pelvis and two 3-pitch-joint legs.

    A yawed ankle (``*_ankle_rpy = "0 0 1.5708"``) wants ``ankle_axis = "1 0 0"``
    to stay a pitch joint. ``virtual_hip_roll`` adds a hip roll joint whose child is
    a massless link (a URDF's way to chain a 2-DoF hip); ``foot_names`` may take the
    names of the spec's own frames (``left_foot``, ``right_foot``); ``velocity_limit``
    [rad/s] is the hips' and ankles'; ``right_foot_box`` the right foot box's length
    and width [m] (the left's is 0.2 x 0.1; both centred 3 cm ahead of the ankle).
    """
    box = '<origin xyz="0 0 -0.15"/><geometry><box size="0.05 0.05 0.3"/></geometry>'
    feet = {
        side: f'<origin xyz="0.03 0 -0.035"/><geometry><box size="{a} {b} 0.03"/></geometry>'
        for side, (a, b) in (("l", (0.2, 0.1)), ("r", right_foot_box))
    }
    parts = [_link("pelvis", 5.0, GOOD_INERTIA, pelvis_collision)]
    sides = (("l", 0.1, left_ankle_rpy, foot_names[0]), ("r", -0.1, right_ankle_rpy, foot_names[1]))
    for side, y, ankle_rpy, foot_name in sides:
        hip_parent = "pelvis"
        if virtual_hip_roll:
            parts.append(f'\n  <link name="{side}_hip_virtual"/>')
            parts.append(
                _joint(f"{side}_hip_roll", "pelvis", f"{side}_hip_virtual", f"0 {y} -0.05",
                       axis="1 0 0")
            )  # fmt: skip
            hip_parent, y = f"{side}_hip_virtual", 0.0
        parts += [
            _link(f"{side}_thigh", 1.0, thigh_inertia, box),
            _link(f"{side}_shank", 1.0, GOOD_INERTIA, box),
            _link(foot_name, 0.5, GOOD_INERTIA, feet[side]),
            _joint(
                f"{side}_hip",
                hip_parent,
                f"{side}_thigh",
                f"0 {y} -0.05" if y else "0 0 0",
                velocity=velocity_limit,
            ),
            _joint(
                f"{side}_knee",
                f"{side}_thigh",
                f"{side}_shank",
                "0 0 -0.3",
                lower=0.0,
                upper=2.5,
                effort=knee_effort,
            ),
            _joint(
                f"{side}_ankle",
                f"{side}_shank",
                foot_name,
                "0 0 -0.3",
                rpy=ankle_rpy,
                axis=ankle_axis,
                velocity=velocity_limit,
            ),
        ]
    text = '<?xml version="1.0"?>\n<robot name="biped">' + "".join(parts) + "\n</robot>\n"
    path = folder / "biped.urdf"
    path.write_text(text)
    return path
