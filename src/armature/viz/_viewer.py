"""The live web viewer: robots in a browser, joint sliders, drag-to-solve IK, playback.

Built on viser (a three.js client served over a local websocket). Every robot shown sits
under its own root node, named after it (or after the manipulator it follows), placed at
its base in the world. See ``docs/viewer.md``.
"""

from __future__ import annotations

import contextlib
import io
import re
import threading
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armature._checks import as_pose
from armature._errors import ArmatureError, InputError
from armature._extras import require
from armature.viz._follow import Follower
from armature.viz._ikdrag import IKDrag
from armature.viz._panel import JointPanel, Toggles
from armature.viz._playback import Playback
from armature.viz._samples import samples_of
from armature.viz._scene import ObstacleNodes, RobotScene, robot_reach

if TYPE_CHECKING:
    from armature.model import Robot

__all__ = ["Viewer"]

# the panel (sliders, status) follows a stream at most this often [s]: each update
# re-renders the page's panel, which costs a CPU-rendered page about as much as the robot
# (measured in docs/viewer.md: 5 updates a second cost 2 of ~16 frames a second)
_PANEL_PERIOD = 0.5


def _viser() -> Any:
    return require("viser", "viz", "the web viewer")


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    # viser prints a banner with its address on start and a line on stop; the viewer
    # reports its own address (Viewer.url), and a library should not write to stdout
    with contextlib.redirect_stdout(io.StringIO()):
        yield


@dataclass
class _Shown:
    """One robot in the viewer."""

    name: str
    robot: Robot
    base: NDArray[np.float64]
    q: NDArray[np.float64]
    scene: RobotScene
    panel: JointPanel
    drag: IKDrag | None  # None for a tree without a tip: no single tool pose to drag
    followed: bool = False
    lock: threading.Lock = field(default_factory=threading.Lock)
    panel_time: float = -np.inf  # when the panel was last brought up to date (monotonic)
    panel_dirty: bool = False  # q moved since then (a throttled stream frame)
    streaming: bool = False  # a playback or a follower moves it: the IK target is hidden
    collision_scene: Any = None  # an armature.collision.Scene checked at every q shown
    obstacles: ObstacleNodes | None = None
    contacts: list[Any] = field(default_factory=list)  # its contacts at q
    redraw: _Redraw | None = None  # told of the collision scene's changes (held here)


class _Redraw:
    """Draws a shown collision scene again when it changes (the scene calls it)."""

    def __init__(self, viewer: Viewer, name: str) -> None:
        self.viewer = viewer
        self.name = name

    def _scene_changed(self, scene: Any) -> None:
        v = self.viewer
        e = v._shown.get(self.name)
        if v.closed or e is None or e.collision_scene is not scene:
            scene._unwatch(self)
            return
        v.show_scene(scene, robot=self.name)


class Viewer:
    """A web page showing robots live, served on this machine.

    ::

        viewer = am.viz.Viewer(am.models.puma560(), port=0)
        print(viewer.url)              # open it in a browser
        viewer.show(q); viewer.play(traj); viewer.follow(arm)
        viewer.show_scene(scene)       # a collision scene: obstacles, links in contact red
        viewer.close()                 # or use it as a context manager

    The page has one slider per joint (moving the robot by FK), toggles for collision
    geometry, link frames and joint axes, and a draggable target at the tool: dragging it
    solves IK live (the closed form's other solutions drawn as translucent ghosts), with
    the residual and the manipulability shown.

    Args:
        robot: The robot to show (more with :meth:`add_robot` or :meth:`follow`), or
            ``None`` for an empty viewer.
        host: Address to serve on; the default serves this machine only.
        port: TCP port; 0 picks a free one. A port in use moves on to the next free one
            (read :attr:`url`).
        collision: Show the collision geometry at start.
        frames: Show the link frames and joint axes at start.
        q: Initial joint positions [rad | m], shape (dof,); default ``robot.q_zero``
            clipped into the limits.
        package_roots: Folders for ``package://`` mesh URIs (as for ``Robot.from_urdf``).
        scene: An :class:`armature.collision.Scene` of ``robot`` to draw and check, as
            :meth:`show_scene` (with ``robot=None``, its robot is shown).

    Raises:
        ArmatureError: viser is not installed (names the extra to install).
    """

    def __init__(
        self,
        robot: Robot | None = None,
        *,
        host: str = "127.0.0.1",
        port: int = 8080,
        collision: bool = False,
        frames: bool = False,
        q: ArrayLike | None = None,
        package_roots: Sequence[str | Path] = (),
        scene: Any = None,
    ) -> None:
        viser = _viser()
        if not isinstance(port, int) or not 0 <= port <= 65535:
            raise InputError("port", f"must be a TCP port in [0, 65535], got {port!r}")
        with _quiet():
            self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self._host = host
        self._closed = False
        self._lock = threading.RLock()
        self._shown: dict[str, _Shown] = {}
        self._followers: list[Follower] = []
        self._playbacks: list[Playback] = []
        self._package_roots = tuple(str(p) for p in package_roots)
        self._show_collision = bool(collision)
        self._show_frames = bool(frames)
        self._show_joint_axes = bool(frames)
        self.server.scene.set_up_direction("+z")
        self._light()
        # the panel beside the 3D canvas, not floating over it: a CPU-rendered page then
        # composites no overlay over a moving scene every frame (about 15 -> 19 frames a
        # second for the panda; docs/viewer.md)
        self.server.gui.configure_theme(control_width="large")
        self.server.gui.main_panel.dock_right()
        self.toggles = Toggles(self.server, collision=collision, frames=frames,
                               on_change=self._toggled)  # fmt: skip
        if robot is None and scene is not None:
            robot = getattr(scene, "robot", None)
        if robot is not None:
            self.add_robot(robot, q=q, scene=scene)

    def _light(self) -> None:
        # viser's defaults are an HDRI environment map (image-based PBR lighting, whose
        # prefiltering stalls a CPU-rendered page for seconds) and a directional light
        # with three shadow cascades (three more passes over the scene every frame).
        # Two plain lights without shadows cost a browser without a GPU little
        # (measured in docs/viewer.md), and lit less brightly than viser's, the light
        # grey of a robot stays grey against the white page.
        scene = self.server.scene
        scene.configure_environment_map(None)
        scene.configure_default_lights(enabled=False, cast_shadow=False)
        # a light's direction runs from its node's position to the origin
        scene.add_light_directional("/lights/key", intensity=2.2, position=(1.0, -1.5, 3.0))
        scene.add_light_hemisphere("/lights/sky", sky_color=(255, 255, 255),
                                   ground_color=(110, 110, 120), intensity=1.3,
                                   position=(0.0, 0.0, 10.0))  # fmt: skip

    # ------------------------------------------------------------------ lifecycle
    @property
    def url(self) -> str:
        """The page's address, e.g. ``"http://127.0.0.1:8080"``."""
        host = "localhost" if self._host in ("0.0.0.0", "::") else self._host
        if ":" in host:
            host = f"[{host}]"
        return f"http://{host}:{self.server.get_port()}"

    @property
    def port(self) -> int:
        """The TCP port served on."""
        return int(self.server.get_port())

    @property
    def robots(self) -> tuple[str, ...]:
        """Names of the robots shown, in the order they were added."""
        return tuple(self._shown)

    @property
    def closed(self) -> bool:
        """True after :meth:`close`."""
        return self._closed

    def close(self) -> None:
        """Stop following and playback and stop serving; safe to call twice."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
        for f in self._followers:
            f.stop()
        for p in self._playbacks:
            p.stop()
        with _quiet():
            self.server.stop()
            # viser's server thread prints a line as it ends; stop() waits for it only 1 s
            thread = getattr(self.server._websock_server, "_server_thread", None)
            if thread is not None:
                thread.join(timeout=5.0)

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "closed" if self._closed else self.url
        return f"Viewer({', '.join(self._shown) or 'no robots'}; {state})"

    def _check_open(self) -> None:
        if self._closed:
            raise ArmatureError("the viewer is closed")

    # ------------------------------------------------------------------ robots
    def add_robot(
        self,
        robot: Robot,
        *,
        name: str | None = None,
        base: ArrayLike | None = None,
        q: ArrayLike | None = None,
        scene: Any = None,
    ) -> str:
        """Show another robot (its own root node, sliders and IK target).

        Args:
            robot: The robot.
            name: Its name in the viewer (default the robot's name).
            base: ``T_world_base``, shape (4, 4) [m]: where its root node sits in the
                world; default identity.
            q: Initial joint positions [rad | m], shape (dof,).
            scene: A collision scene of this robot to draw and check (:meth:`show_scene`).

        Returns:
            The name it is shown under.

        Raises:
            InputError: The name is taken or malformed, or base / q / scene is malformed.
        """
        from armature.model import Robot as _Robot

        self._check_open()
        if not isinstance(robot, _Robot):
            raise InputError("robot", f"expected an armature Robot, got {type(robot).__name__}")
        name = robot.name if name is None else name
        if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.\-]+", name):
            raise InputError("name", f"must be letters, digits, '_', '.' or '-', got {name!r}")
        if name in self._shown:
            raise InputError("name", f"a robot named {name!r} is already shown")
        T = np.eye(4) if base is None else _pose(base, "base")
        q0 = self._initial_q(robot, q)
        if scene is not None:
            _check_scene(scene, robot, name)
        with self._lock:
            nodes = RobotScene(self.server, robot, f"/{name}", T, q0,
                               package_roots=self._package_roots)  # fmt: skip
            nodes.show_collision(self._show_collision)
            nodes.show_frames(self._show_frames)
            nodes.show_joint_axes(self._show_joint_axes)

            def slid(qs: NDArray[np.float64], _n: str = name) -> None:
                self._apply(_n, qs, source="slider")

            def solved(qs: NDArray[np.float64], _n: str = name) -> None:
                self._apply(_n, qs, source="ik")

            panel = JointPanel(self.server, name, robot, q0, slid)
            entry = _Shown(name, robot, T, q0, nodes, panel, None)
            if robot.tip_link is not None:
                entry.drag = IKDrag(self.server, nodes, lambda: entry.q.copy(), solved,
                                    panel.set_status)  # fmt: skip
            self._shown[name] = entry
            if scene is not None:
                self._attach_scene(entry, scene)
            self._status(entry)
            if len(self._shown) == 1:
                self._aim_camera(robot, T, q0)
        return name

    def _initial_q(self, robot: Robot, q: ArrayLike | None) -> NDArray[np.float64]:
        if q is None:
            lo = np.where(np.isfinite(robot.lower), robot.lower, -np.inf)
            hi = np.where(np.isfinite(robot.upper), robot.upper, np.inf)
            return np.clip(robot.q_zero, lo, hi)
        return _q(robot, q)

    def _aim_camera(
        self, robot: Robot, T_world_base: NDArray[np.float64], q: NDArray[np.float64]
    ) -> None:
        # frame the robot as it stands: the box around its link origins, seen from the
        # front right and a little above
        poses = robot.fk_all(q)
        pts = np.array(
            [T_world_base[:3, :3] @ T[:3, 3] + T_world_base[:3, 3] for T in poses.values()]
        )
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        size = max(float(np.max(hi - lo)), 0.2)
        centre = 0.5 * (lo + hi)
        away = np.array([1.0, -1.25, 0.6])
        away /= np.linalg.norm(away)
        cam = self.server.initial_camera
        cam.look_at = tuple(centre)
        cam.position = tuple(centre + away * 2.2 * size)
        self._add_floor(T_world_base[:3, 3], robot_reach(robot))

    def _add_floor(self, origin: NDArray[np.float64], reach: float) -> None:
        # a floor of plain line segments: viser's grid is a screen-filling shader plane,
        # which costs a browser without a GPU (a CPU rasteriser) more than the robot
        half = reach
        step = max(0.05, round(reach / 8, 2))
        ticks = np.arange(-np.floor(half / step), np.floor(half / step) + 1) * step
        segs = []
        for x in ticks:
            segs.append([[x, -half, 0.0], [x, half, 0.0]])
            segs.append([[-half, x, 0.0], [half, x, 0.0]])
        pts = np.asarray(segs, dtype=np.float32) + np.asarray(origin, dtype=np.float32)
        self.server.scene.add_line_segments("/floor", points=pts, colors=(0.78, 0.78, 0.80),
                                            thickness=1.0, thickness_units="screen")  # fmt: skip

    def _entry(self, robot: str | None) -> _Shown:
        self._check_open()
        if robot is None:
            if not self._shown:
                raise InputError("robot", "the viewer shows no robot yet (add_robot)")
            if len(self._shown) > 1:
                raise InputError("robot", f"name the robot: one of {sorted(self._shown)}")
            return next(iter(self._shown.values()))
        if robot not in self._shown:
            raise InputError("robot", f"no robot {robot!r} in the viewer; shown: "
                                      f"{sorted(self._shown)}")  # fmt: skip
        return self._shown[robot]

    # ------------------------------------------------------------------ state
    def q(self, robot: str | None = None) -> NDArray[np.float64]:
        """The joint positions shown [rad | m], shape (dof,) (a copy).

        Args:
            robot: Which robot (needed when several are shown).
        """
        return self._entry(robot).q.copy()

    def show(self, q: ArrayLike, *, robot: str | None = None) -> None:
        """Draw a robot at q; the sliders and the IK target follow.

        Args:
            q: Joint positions [rad | m], shape (dof,).
            robot: Which robot (needed when several are shown).

        Raises:
            InputError: q has the wrong shape or a non-finite entry, or no such robot.
        """
        e = self._entry(robot)
        self._apply(e.name, _q(e.robot, q), source="show")

    def _apply(self, name: str, q: NDArray[np.float64], *, source: str) -> None:
        if self._closed:
            raise ArmatureError("the viewer is closed")
        e = self._shown[name]
        with e.lock:
            e.q = np.array(q, dtype=np.float64)
            e.scene.set_q(e.q)
            if e.collision_scene is not None:
                self._check_contacts(e)
            now = time.monotonic()
            if source in ("play", "follow") and not e.streaming:
                # the next frame would overwrite a drag anyway, and the gizmo (arrows,
                # rings, planes) costs a CPU-rendered page more than the robot: it
                # comes back when the motion rests (_flush)
                e.streaming = True
                if e.drag is not None:
                    e.drag.handle.visible = False
            # a stream (playback, following) moves the robot every frame but the panel
            # only a few times a second: each slider write re-renders the page's panel,
            # which costs a CPU-rendered browser more than the whole 3D scene
            if source in ("play", "follow") and now - e.panel_time < _PANEL_PERIOD:
                e.panel_dirty = True
                return
            self._update_panel(e, source, now)

    def _update_panel(self, e: _Shown, source: str, now: float) -> None:
        e.panel_time, e.panel_dirty = now, False
        if source not in ("play", "follow") and e.streaming:
            # moved by hand (show, slider) during a stream: the target is usable again
            e.streaming = False
            if e.drag is not None:
                e.drag.handle.visible = True
        if source != "slider":
            e.panel.set_q(e.q)
        if source != "ik" and e.drag is not None:
            e.drag.place_at(e.q)
            e.drag.hide_ghosts()
            self._status(e)
        elif e.drag is None and e.collision_scene is not None:
            self._status(e)  # a tree: its status line only lists the contacts

    def _flush(self, name: str) -> None:
        """Bring the panel up to the robot's q after throttled stream frames."""
        if self._closed:
            return
        e = self._shown[name]
        with e.lock:
            if e.panel_dirty:
                self._update_panel(e, "show", time.monotonic())
            if e.streaming:
                e.streaming = False
                if e.drag is not None:
                    e.drag.handle.visible = True

    def _status(self, e: _Shown) -> None:
        if e.robot.tip_link is None:
            leaves = ", ".join(e.robot.leaves)
            text = f"a tree ({leaves}): view it with a tip for IK"
        else:
            text = f"manipulability {float(e.robot.manipulability(e.q)):.4g}"
        if e.contacts:
            pairs = ", ".join(f"{c.a} - {c.b}" for c in e.contacts[:3])
            more = f" (+{len(e.contacts) - 3})" if len(e.contacts) > 3 else ""
            text += f"; in contact: {pairs}{more}"
        e.panel.set_status(text)

    def _toggled(self, collision: bool, frames: bool, joint_axes: bool) -> None:
        self._show_collision, self._show_frames = collision, frames
        self._show_joint_axes = joint_axes
        with self._lock:
            for e in self._shown.values():
                e.scene.show_collision(collision)
                e.scene.show_frames(frames)
                e.scene.show_joint_axes(joint_axes)

    def set_display(
        self,
        *,
        collision: bool | None = None,
        frames: bool | None = None,
        joint_axes: bool | None = None,
    ) -> None:
        """Set the display toggles (as the panel's check boxes do); ``None`` keeps one."""
        self._check_open()
        if collision is not None:
            self.toggles.collision.value = bool(collision)
        if frames is not None:
            self.toggles.frames.value = bool(frames)
        if joint_axes is not None:
            self.toggles.joint_axes.value = bool(joint_axes)

    # ------------------------------------------------------------------ collisions
    def show_scene(self, scene: Any, *, robot: str | None = None) -> None:
        """Draw a collision scene's obstacles with a robot and highlight contacts.

        The obstacles are drawn in the robot's base frame (as the scene checks them), under
        its root node. At every configuration shown from then on (``show``, sliders, IK,
        playback, following) the scene is checked and the links and obstacles in contact
        (:meth:`Scene.contacts <armature.collision.Scene.contacts>`) are drawn red. The
        check costs one compiled ``in_collision`` per frame; contacts are listed, and
        meshes recoloured, only when it finds one. A change of the scene (objects added,
        moved or removed, pairs allowed) is drawn as it is made; ``scene=None`` takes it
        away.

        Args:
            scene: An :class:`armature.collision.Scene` of the robot, or ``None``.
            robot: Which robot (needed when several are shown).

        Raises:
            InputError: Not a Scene, or a scene of another robot (other joints or links).
        """
        e = self._entry(robot)
        if scene is not None:
            _check_scene(scene, e.robot, e.name)
        with self._lock, e.lock:
            if e.obstacles is not None:
                e.obstacles.remove()
                e.obstacles = None
            if e.redraw is not None and e.collision_scene is not scene:
                e.collision_scene._unwatch(e.redraw)
                e.redraw = None
            if scene is None:
                e.collision_scene, e.contacts = None, []
                e.scene.highlight(())
            else:
                self._attach_scene(e, scene)
            self._status(e)

    def _attach_scene(self, e: _Shown, scene: Any) -> None:
        e.collision_scene = scene
        if e.redraw is None:
            e.redraw = _Redraw(self, e.name)
            scene._watch(e.redraw)
        e.obstacles = ObstacleNodes(self.server, scene, e.scene.root)
        self._check_contacts(e)

    def _check_contacts(self, e: _Shown) -> None:
        sc = e.collision_scene
        # the compiled yes/no check is a few microseconds; the contact list (every pair's
        # distance) only when it says yes
        e.contacts = sc.contacts(e.q) if sc.in_collision(e.q) else []
        names = {n for c in e.contacts for n in (c.a, c.b)}
        e.scene.highlight(n for n in names if n in e.scene.nodes)
        if e.obstacles is not None:
            e.obstacles.highlight(names)

    def contacts(self, robot: str | None = None) -> list[Any]:
        """The contacts of the robot's collision scene at the configuration shown.

        Returns:
            :class:`armature.collision.Contact` items, closest first; ``[]`` when free or
            without a scene.
        """
        return list(self._entry(robot).contacts)

    # ------------------------------------------------------------------ IK
    def solve_ik(self, T_target: ArrayLike, *, robot: str | None = None) -> Any:
        """Move the IK target to a pose and solve, as dragging it in the page does.

        Args:
            T_target: Tool pose in the robot's base frame, shape (4, 4) [m].
            robot: Which robot (needed when several are shown).

        Returns:
            The IKResult. On failure the robot keeps its last good configuration.
        """
        e = self._entry(robot)
        T = _pose(T_target, "T_target")
        if e.drag is None:
            raise InputError("robot", f"{e.name} is a tree without a tip: no tool pose to solve")
        from armature.viz._scene import pose_args

        wxyz, pos = pose_args(T)
        e.drag.handle.wxyz = wxyz
        e.drag.handle.position = pos
        e.drag.solve(T)
        return e.drag.last

    def ik_ghosts(self, robot: str | None = None) -> list[NDArray[np.float64]]:
        """The configurations drawn as ghosts (other closed-form solutions), each (dof,)."""
        e = self._entry(robot)
        return [] if e.drag is None else [q.copy() for q in e.drag.ghost_qs]

    # ------------------------------------------------------------------ motion
    def play(
        self,
        traj: Any,
        *,
        speed: float = 1.0,
        loop: bool = False,
        robot: str | None = None,
    ) -> Playback:
        """Play a motion on a robot, with play/pause/scrub controls and the tool path drawn.

        Returns at once; the motion plays in the background (``.wait()`` blocks to the end).

        Args:
            traj: An ``am.Trajectory``, a controller ``Log`` (``arm.log()``: its measured
                positions) or :class:`Samples` (``read_trajectory_json``).
            speed: Playback speed, a factor of real time (> 0).
            loop: Start again at the end.
            robot: Which robot (needed when several are shown).

        Returns:
            The playback (``pause``, ``resume``, ``seek``, ``wait``, ``stop``).

        Raises:
            InputError: An unknown motion type, joints that do not match the robot's, or a
                bad speed.
        """
        e = self._entry(robot)
        samples = samples_of(traj)
        if samples.q.shape[1] != e.robot.dof:
            joints = ", ".join(e.robot.joint_names)
            raise InputError(
                "traj",
                f"{samples.q.shape[1]} joints per sample, but {e.name} has {e.robot.dof}"
                f" ({joints})",
            )
        if samples.joint_names is not None and tuple(samples.joint_names) != e.robot.joint_names:
            raise InputError("traj", f"joints {list(samples.joint_names)} do not match {e.name}'s"
                                     f" {list(e.robot.joint_names)}")  # fmt: skip
        for p in self._playbacks:
            p.stop()
        self._playbacks.clear()
        # a tree has no single tool: no path line
        tool = np.zeros((0, 3)) if e.drag is None else np.asarray(e.robot.fk(samples.q))[:, :3, 3]

        def frame(qs: NDArray[np.float64], _n: str = e.name) -> None:
            self._apply(_n, qs, source="play")

        pb = Playback(self.server, samples, e.scene.root, tool, frame, speed=speed, loop=loop,
                      reach=robot_reach(e.robot), flush=lambda: self._flush(e.name))  # fmt: skip
        self._playbacks.append(pb)
        return pb

    def follow(self, arm_or_controller: Any, *, fps: float = 30.0) -> Follower:
        """Follow a running controller live: all its arms, or one manipulator.

        Each arm is shown under its manipulator's name at its base in the world (a robot
        the viewer already shows under that name, or the viewer's only robot when it is
        the arm's model, is reused). A background thread reads the measured joint
        positions at up to ``fps``; the control loop never waits for it, and a closed
        viewer or browser tab changes nothing in the loop.

        Args:
            arm_or_controller: An ``am.Controller`` (every attached arm) or an
                ``am.Manipulator``.
            fps: Highest update rate [Hz].

        Returns:
            The follower (``stop()``, ``running``, ``frames``).

        Raises:
            InputError: Neither a controller nor a manipulator, or no arms attached.
        """
        from armature.control import Controller, Manipulator

        self._check_open()
        if isinstance(arm_or_controller, Controller):
            arms = list(arm_or_controller.arms)
        elif isinstance(arm_or_controller, Manipulator):
            arms = [arm_or_controller]
        else:
            got = type(arm_or_controller).__name__
            raise InputError(
                "arm_or_controller", f"expected an am.Controller or am.Manipulator, got {got}"
            )
        if not arms:
            raise InputError("arm_or_controller", "the controller has no arms attached")
        names = [self._bind_arm(arm) for arm in arms]

        def frame(name: str, qs: NDArray[np.float64]) -> None:
            self._apply(name, qs, source="follow")

        f = Follower(arms, names, frame, fps, flush=self._flush)
        self._followers.append(f)
        return f

    def _bind_arm(self, arm: Any) -> str:
        T_world_base = np.asarray(arm.base, dtype=np.float64)
        e = self._shown.get(arm.name)
        if e is None:
            alone = list(self._shown.values())
            if len(alone) == 1 and alone[0].robot is arm.robot and not alone[0].followed:
                e = alone[0]
        if e is None:
            name = self.add_robot(arm.robot, name=arm.name, base=T_world_base, q=arm.q)
            e = self._shown[name]
        elif e.robot.dof != arm.robot.dof:
            raise InputError(
                "arm_or_controller",
                f"{arm.name} has {arm.robot.dof} joints but the viewer's {e.name} has"
                f" {e.robot.dof}",
            )
        else:
            e.base = T_world_base
            e.scene.set_base(T_world_base)
        e.followed = True
        return e.name


def _q(robot: Robot, q: ArrayLike) -> NDArray[np.float64]:
    try:
        a = np.asarray(q, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError("q", f"expected {robot.dof} numbers, got {q!r}") from None
    if a.shape != (robot.dof,):
        raise InputError("q", f"expected shape ({robot.dof},) for {list(robot.joint_names)},"
                              f" got {a.shape}")  # fmt: skip
    if not np.all(np.isfinite(a)):
        raise InputError("q", "must be finite")
    return a


def _check_scene(scene: Any, robot: Robot, name: str) -> None:
    from armature.collision import Scene

    if not isinstance(scene, Scene):
        raise InputError("scene", f"expected an armature.collision.Scene, got "
                                  f"{type(scene).__name__}")  # fmt: skip
    other = scene.robot
    if other is robot:
        return
    if other.joint_names != robot.joint_names or tuple(other.links) != tuple(robot.links):
        raise InputError("scene", f"a scene of {other.name} ({list(other.joint_names)}), not of"
                                  f" {name} ({list(robot.joint_names)})")  # fmt: skip


def _pose(T: ArrayLike, argument: str) -> NDArray[np.float64]:
    # the one pose rule (armature._checks), as robot.ik and the planners apply it
    return as_pose(T, argument)
