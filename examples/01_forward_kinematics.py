"""Forward kinematics and Jacobians of a URDF robot and of a DH table, side by side."""

from __future__ import annotations

import numpy as np

import armature as am


def main() -> None:
    # a bundled URDF (the Franka Panda) and the same arm as Franka's modified-DH table
    urdf = am.models.load_bundled("panda_urdf")  # tip: panda_link8
    dh = am.models.panda()  # flange = tool transform Tz(0.107)
    q = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])

    T_urdf, T_dh = urdf.fk(q), dh.fk(q)
    print("tip pose from the URDF:\n", np.round(T_urdf, 6))
    print("URDF vs DH (max |ΔT|):", np.abs(T_urdf - T_dh).max())

    J = urdf.jacobian(q)  # (6, 7), rows [v; ω] in base axes
    print("Jacobian shape", J.shape, "manipulability", round(urdf.manipulability(q), 5))

    # differential motion: a small joint step moves the tip by J · dq, to first order
    dq = 1e-4 * np.ones(7)
    dT = urdf.fk(q + dq) - T_urdf
    print("predicted dx", np.round(J[:3] @ dq, 8), "actual", np.round(dT[:3, 3], 8))

    # batch: 10,000 configurations in one call
    Q = urdf.random_q(10_000, seed=0)
    print("batch FK:", urdf.fk(Q).shape)

    # a DH table of your own (standard convention): a planar 2R arm with a prismatic joint
    table = am.DH.standard(
        [
            {"a": 0.5},
            {"a": 0.4},
            {"type": "prismatic", "qlim": (0.0, 0.2)},
        ],
        name="2rp",
    )
    arm = am.Robot.from_dh(table)
    print(arm.name, arm.joint_names, arm.fk(np.array([0.3, -0.2, 0.1]))[:3, 3])


if __name__ == "__main__":
    main()
