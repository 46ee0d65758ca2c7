"""A Panda at a table: load a scene file, check configurations, plan around the obstacles.

Run from anywhere: ``python examples/collision_panda.py`` (``--view`` opens the viewer,
with the links in contact drawn red). The scene is examples/scenes/panda_table.toml;
the robot and its collision meshes are the copies in tests/robots.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import armature as am
from armature.collision import load_scene

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ROOT / "tests" / "robots" / "packages"

robot = am.Robot.from_urdf(ROOT / "tests" / "robots" / "franka_panda.urdf",
                           package_roots=[PACKAGES])  # fmt: skip
scene = load_scene(ROOT / "examples" / "scenes" / "panda_table.toml", robot,
                   package_roots=[PACKAGES])  # fmt: skip
print(scene)

# the last joint is the gripper's finger (0.02 m open)
left = np.array([-1.0, 0.3, 0.0, -2.2, 0.0, 2.5, 0.785, 0.02])
right = np.array([1.0, 0.3, 0.0, -2.2, 0.0, 2.5, 0.785, 0.02])
into_ball = np.array([0.6, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785, 0.02])

for name, q in (("left", left), ("right", right), ("into the ball", into_ball)):
    hit = scene.in_collision(q)
    print(f"{name:>14}: {'in collision' if hit else 'free'}, distance {scene.distance(q):+.4f} m")
    for c in scene.contacts(q):
        print(f"{'':>16}{c.a} - {c.b}: {c.distance:+.4f} m")

# the straight joint line from left to right sweeps through the post and the ball
hit = scene.check_path(np.vstack([left, right]))
if hit is not None:
    print(f"straight line: {hit.a} - {hit.b} at path fraction {hit.fraction:.3f}")

from armature.collision import plan_motion, plan_path  # noqa: E402

res = plan_path(scene, left, right, timeout=2.0, seed=0)
print(f"plan_path: {'found' if res.success else res.reason}, {len(res.q)} waypoints,"
      f" {res.time * 1e3:.1f} ms")  # fmt: skip
if res.success:
    traj = plan_motion(scene, left, right, profile="jerk", timeout=2.0, seed=0)
    t = np.linspace(0.0, traj.duration, 400)
    q, _, _ = traj.sample(t)
    print(
        f"plan_motion: {traj.duration:.2f} s; timed motion free: "
        f"{not np.any(scene.in_collision(q))}"
    )

    if "--view" in sys.argv:
        from armature.viz import Viewer

        with Viewer(robot, port=8080, scene=scene, package_roots=[PACKAGES]) as viewer:
            print(f"open {viewer.url}; Ctrl-C to stop")
            viewer.play(traj, loop=True).wait()
