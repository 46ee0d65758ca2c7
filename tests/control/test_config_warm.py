"""``movej(position, config=...)``: ik_all's kernel is warmed on demand, off the cycle.

The controller's warm-up no longer compiles the closed form's all-solutions kernel for
every arm (issue 19: only a ``config=`` needs it). The manipulator compiles it in the
user's process when the first such segment is queued, and the loop loads it (in its
planner thread under the real clock) before that segment starts.
"""

from __future__ import annotations

import numpy as np
import pytest

import armature as am
from armature.spatial import transl

PARK = np.array([0.0, -np.pi / 4, -np.pi / 4, 0.0, np.pi / 4, 0.0])


@pytest.mark.parametrize("clock", ["sim", "real"])
def test_movej_with_a_config_reaches_that_configurations_solution(clock):
    robot = am.models.puma560()
    T = transl(0.0, 0.05, -0.05) @ robot.fk(PARK)
    with am.Controller(rate=500, clock=clock) as ctl:
        arm = ctl.attach(robot, q0=PARK)
        pos = am.Position("g", lhs=[arm.T6], rhs=[am.Transform.const("G", T)])
        for cfg in ("left,below,noflip", "left,above,noflip"):
            want = robot.ik(T, q0=arm.q, config=cfg)
            assert want.success
            arm.movej(pos, config=cfg, speed=0.5)
            arm.wait()
            assert np.allclose(robot.fk(arm.q), T, atol=1e-6)
            d = (arm.q - want.q + np.pi) % (2 * np.pi) - np.pi  # the same angles
            assert np.abs(d).max() < 1e-6, (cfg, arm.q, want.q)
        log = arm.log()
        lim = arm.limits
    assert np.all(np.abs(log.qd) <= lim.velocity * (1 + 1e-9))
    assert np.all(np.abs(log.qdd) <= lim.acceleration * (1 + 1e-9))
