"""Built-in DH models (UR5, iiwa 14, LWR 4, Panda, planar 3R), with their sources.

The PUMA 560 and the Stanford arm, which have several published variants, have their own
modules. Each model is checked against an independent source in ``tests/models`` (the
bundled URDF of the same robot, or published FK values).
"""

from __future__ import annotations

import math

import numpy as np

from armature.model._dh import DH, DHRow
from armature.model._robot import Robot

__all__ = [
    "iiwa14",
    "kuka_iiwa14",
    "kuka_lwr4",
    "lwr4",
    "panda",
    "planar3r",
    "ur5",
]

_pi = math.pi
_deg = math.pi / 180.0


def planar3r(l1: float = 1.0, l2: float = 1.0, l3: float = 0.5) -> Robot:
    """A planar 3R arm in the x-y plane with link lengths l1, l2, l3 [m] (standard DH).

    Joints are unbounded (continuous); the tip is the end of link 3.
    """
    rows = [DHRow(a=l1), DHRow(a=l2), DHRow(a=l3)]
    return Robot.from_dh(DH.standard(rows, name="planar3r"))


def ur5() -> Robot:
    """Universal Robots UR5 (CB3): UR's DH table with the ros-industrial URDF's limits.

    Kinematics: Universal Robots, UR5/CB3 user manual (software 3.x), Appendix B, Table B.4
    ("UR5 series 3"), standard DH: d1 = 0.089159, a2 = −0.425, a3 = −0.39225, d4 = 0.10915,
    d5 = 0.09465, d6 = 0.0823 m. These are the kinematics of ros-industrial's
    ``ur_description`` UR5 (kinetic-devel), bundled as ``ur5_urdf`` (equal to 1e-9 up to its
    base and tool frames, tested), whose joint names and limits are used: ±2π, except the
    elbow ±π; 3.15 rad/s (arm) and 3.2 rad/s (wrist); 150 / 28 N·m. No named positions.
    """
    d = [0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823]
    a = [0.0, -0.425, -0.39225, 0.0, 0.0, 0.0]
    alpha = [_pi / 2, 0.0, 0.0, _pi / 2, -_pi / 2, 0.0]
    # the URDF's own decimals (6.28318530718, 3.14159265359), so both models agree exactly
    lim = [6.28318530718, 6.28318530718, 3.14159265359, 6.28318530718, 6.28318530718, 6.28318530718]
    vel = [3.15, 3.15, 3.15, 3.2, 3.2, 3.2]
    eff = [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]
    names = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
             "wrist_2_joint", "wrist_3_joint"]  # fmt: skip
    rows = [
        DHRow(d=d[i], a=a[i], alpha=alpha[i], qlim=(-lim[i], lim[i]), velocity=vel[i],
              effort=eff[i], name=n)
        for i, n in enumerate(names)
    ]  # fmt: skip
    return Robot.from_dh(DH.standard(rows, name="ur5"))


def _iiwa_rows(d1: float, d3: float, d5: float, d7: float, lim_deg, vel) -> list[DHRow]:  # type: ignore[no-untyped-def]
    alpha = [-_pi / 2, _pi / 2, _pi / 2, -_pi / 2, -_pi / 2, _pi / 2, 0.0]
    d = [d1, 0.0, d3, 0.0, d5, 0.0, d7]
    return [
        DHRow(d=d[i], alpha=alpha[i], qlim=(-lim_deg[i] * _deg, lim_deg[i] * _deg),
              velocity=vel[i] * _deg, name=f"joint_a{i + 1}")
        for i in range(7)
    ]  # fmt: skip


def kuka_iiwa14() -> Robot:
    """KUKA LBR iiwa 14 R820 after KUKA's specification (standard DH).

    KUKA Roboter GmbH, *LBR iiwa 7 R800, LBR iiwa 14 R820* specification, technical data of
    the R820: lengths 360 / 420 / 400 mm between the axis crossings and 126 mm to the flange;
    ranges ±170, ±120, ±170, ±120, ±170, ±120, ±175 deg; speeds 85, 85, 100, 75, 130, 135,
    135 deg/s. The bundled ros-industrial URDF (``iiwa14_urdf``) has the same limits to its
    4 decimals and the same kinematics apart from a 0.436 mm CAD offset (both tested).
    No named positions.
    """
    lim = [170, 120, 170, 120, 170, 120, 175]
    vel = [85, 85, 100, 75, 130, 135, 135]
    return Robot.from_dh(DH.standard(_iiwa_rows(0.36, 0.42, 0.40, 0.126, lim, vel), name="iiwa14"))


def kuka_lwr4() -> Robot:
    """KUKA LWR 4+ (standard DH, the iiwa's frame layout).

    Lengths 310 / 400 / 390 mm between the axis crossings and 78 mm to the flange; ranges
    ±170 (axes 1, 3, 5, 7) and ±120 deg (axes 2, 4, 6); speeds 110, 110, 128, 128, 204,
    184, 184 deg/s: the figures of KUKA's LWR 4+ specification as usually quoted. No public
    copy of that sheet or a KUKA URDF was at hand to test against, so unlike the other
    built-in models this one is not checked against its source.
    """
    lim = [170, 120, 170, 120, 170, 120, 170]
    vel = [110, 110, 128, 128, 204, 184, 184]
    return Robot.from_dh(DH.standard(_iiwa_rows(0.31, 0.40, 0.39, 0.078, lim, vel), name="lwr4"))


#: The iiwa 14 and the LWR 4+ under the names :func:`armature.models.get` takes.
iiwa14 = kuka_iiwa14
lwr4 = kuka_lwr4


def panda() -> Robot:
    """Franka Emika Panda to its flange, after Franka's specification (modified DH).

    Franka Control Interface documentation, "Robot and interface specifications"
    (frankaemika.github.io/docs, the Panda's page): a = 0, 0, 0, 0.0825, −0.0825, 0, 0.088;
    d = 0.333, 0, 0.316, 0, 0.384, 0, 0; α = 0, −π/2, π/2, π/2, −π/2, π/2, π/2; flange
    d = 0.107 m (the tool transform); the joint position, velocity, acceleration, jerk and
    torque limits of the same page. The named position ``ready`` is libfranka's examples'
    start pose (0, −π/4, 0, −3π/4, 0, π/2, π/4). The bundled ``panda_urdf``
    (franka_description) has the same kinematics to 1e-9 and the same limits (both tested).
    """
    a = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088]
    d = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0]
    alpha = [0.0, -_pi / 2, _pi / 2, _pi / 2, -_pi / 2, _pi / 2, _pi / 2]
    lo = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
    hi = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
    vel = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]
    acc = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]
    jerk = [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0]
    eff = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
    rows = [
        DHRow(a=a[i], d=d[i], alpha=alpha[i], qlim=(lo[i], hi[i]), velocity=vel[i],
              acceleration=acc[i], jerk=jerk[i], effort=eff[i], name=f"panda_joint{i + 1}")
        for i in range(7)
    ]  # fmt: skip
    tool = np.eye(4)
    tool[2, 3] = 0.107
    named = {"ready": np.array([0, -_pi / 4, 0, -3 * _pi / 4, 0, _pi / 2, _pi / 4])}
    return Robot.from_dh(DH.modified(rows, tool=tool, name="panda", named=named))
