"""A table of invalid requests: each raises a typed armature error naming joint, quantity, value."""

from __future__ import annotations

import numpy as np
import pytest

import armature as am
from armature.trajectory import plan_joint, plan_path

PANDA = am.models.panda()
N = PANDA.joint_names
Q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
Q1 = np.array([1.0, 0.1, 0.2, -1.6, 0.2, 2.2, 1.0])
LO, HI = PANDA.lower, PANDA.upper
V, A = PANDA.velocity_limits, PANDA.acceleration_limits


def _with(q, i, x):
    q = q.copy()
    q[i] = x
    return q


CASES = []
# 1-14: a goal or a start outside the position range, every joint, both sides
for i in range(7):
    CASES.append((f"goal above {N[i]}", dict(q_start=Q0, q_goal=_with(Q1, i, HI[i] + 0.1)),
                  am.JointLimitError, N[i], "position", HI[i] + 0.1))  # fmt: skip
    CASES.append((f"start below {N[i]}", dict(q_start=_with(Q0, i, LO[i] - 0.2), q_goal=Q1),
                  am.JointLimitError, N[i], "position", LO[i] - 0.2))  # fmt: skip
# 15-21: a start velocity above the limit (jerk profile)
for i in range(7):
    CASES.append((f"v_start {N[i]}", dict(q_start=Q0, q_goal=Q1, profile="jerk",
                  v_start=_with(np.zeros(7), i, 1.5 * V[i])),
                  am.LimitError, N[i], "velocity", 1.5 * V[i]))  # fmt: skip
# 22-28: a goal acceleration above the limit (quintic)
for i in range(7):
    CASES.append((f"a_goal {N[i]}", dict(q_start=Q0, q_goal=Q1, profile="quintic",
                  a_goal=_with(np.zeros(7), i, -2 * A[i]), duration=5.0),
                  am.LimitError, N[i], "acceleration", -2 * A[i]))  # fmt: skip
# 29-35: a via point outside the range
for i in range(7):
    CASES.append((f"via {N[i]}", dict(q_start=np.stack([Q0, _with(Q1, i, HI[i] + 0.05), Q0]),
                  profile="jerk"), am.JointLimitError, N[i], "position", HI[i] + 0.05))  # fmt: skip
# 36-42: a duration too short for a joint moving alone
for i in range(7):
    CASES.append((f"short duration {N[i]}", dict(q_start=Q0, q_goal=_with(Q0, i, Q0[i] + 0.5
                  if Q0[i] + 0.5 < HI[i] else Q0[i] - 0.5), profile="trapezoid", duration=0.05),
                  am.LimitError, N[i], "duration", 0.05))  # fmt: skip
# 43-46: a too-short duration on polynomial profiles is reported as the broken peak
for p in ("quintic", "cubic"):
    CASES.append((f"{p} too fast", dict(q_start=Q0, q_goal=_with(Q0, 0, 2.0), profile=p,
                  duration=0.2, v_max=10.0, a_max=1000.0, j_max=1e6), am.LimitError, N[0],
                  "velocity", None))  # fmt: skip
    CASES.append((f"{p} too fast acc", dict(q_start=Q0, q_goal=_with(Q0, 0, 2.0), profile=p,
                  duration=0.5, v_max=100.0, a_max=5.0, j_max=1e6), am.LimitError, N[0],
                  "acceleration", None))  # fmt: skip
# 47-49: bad limit arguments (InputError naming the joint and the value)
for i in (0, 3, 6):
    CASES.append((f"negative v_max {N[i]}", dict(q_start=Q0, q_goal=Q1,
                  v_max=_with(V, i, -1.0)), am.InputError, N[i], "v_max", -1.0))  # fmt: skip
# 50: a joint without an acceleration limit for a trapezoid
UR5 = am.models.ur5()
CASES.append(("trapezoid needs a_max", dict(robot=UR5, q_start=np.zeros(6), q_goal=np.ones(6),
              profile="trapezoid"), am.LimitError, UR5.joint_names[0], "acceleration",
              float("inf")))  # fmt: skip
# 51: a quintic whose jerk limit is broken by the requested duration
CASES.append(("quintic jerk", dict(q_start=Q0, q_goal=_with(Q0, 0, 2.0), profile="quintic",
              duration=2.0, j_max=_with(np.full(7, 1e4), 0, 10.0)), am.LimitError, N[0],
              "jerk", None))  # fmt: skip

assert len(CASES) >= 40


@pytest.mark.parametrize("name,kw,exc,joint,quantity,value", CASES, ids=[c[0] for c in CASES])
def test_invalid_request(name, kw, exc, joint, quantity, value):
    kw = dict(kw)
    robot = kw.pop("robot", PANDA)
    with pytest.raises(exc) as info:
        plan_joint(robot, **kw)
    err = info.value
    text = str(err)
    assert joint in text, text
    if isinstance(err, am.LimitError):
        assert err.joint == joint
        assert err.quantity == quantity
        if value is not None:
            assert err.value == pytest.approx(value)
        assert err.value is not None
    else:
        assert quantity in text
        assert f"{value:g}" in text or repr(value) in text, text


def test_bad_arguments():
    with pytest.raises(am.InputError):
        plan_joint(PANDA, Q0, Q1, "septic")
    with pytest.raises(am.InputError):
        plan_joint(PANDA, Q0[:3], Q1)
    with pytest.raises(am.InputError):
        plan_joint(PANDA, Q0, Q1, duration=-1.0)
    with pytest.raises(am.InputError):
        plan_joint(PANDA, Q0, Q1, speed_scale=0.0)
    with pytest.raises(am.InputError):
        plan_joint(PANDA, Q0, Q1, sync="space")
    with pytest.raises(am.InputError):
        plan_path(PANDA, np.stack([Q0, Q0, Q1]))
    with pytest.raises(am.InputError):
        plan_joint(PANDA, Q0, [np.nan] * 7)
