"""Collision-aware motion: a robot's URDF collision geometry, obstacles, exact checks, planning.

::

    scene = am.Scene(robot)                       # the links' <collision> geometry, SRDF pairs
    scene.add_box("table", size=(1.0, 0.8, 0.04), pose=T)
    scene.in_collision(q); scene.distance(q); scene.contacts(q); scene.check_path(Q)
    res = am.plan_path(scene, q_start, q_goal)    # RRT-Connect + shortcutting, compiled
    res = am.plan_to_pose(scene, q_start, T_goal) # to the nearest free IK solution (free_ik)

Checks run GJK (compiled) on sphere-swept convex cores: boxes, cylinders, spheres,
capsules and convex meshes are exact; a non-convex mesh is culled by its hull and decided
by its triangles and a containment test (compiled too).
"""

from armature.collision._planning import plan_motion, plan_path
from armature.collision._pose_goal import free_ik, plan_to_pose
from armature.collision._result import Contact, PathHit, PathResult
from armature.collision._scene import Scene
from armature.collision._scene_file import load_scene
from armature.collision._shapes import Shape

__all__ = [
    "Contact",
    "PathHit",
    "PathResult",
    "Scene",
    "Shape",
    "free_ik",
    "load_scene",
    "plan_motion",
    "plan_path",
    "plan_to_pose",
]
