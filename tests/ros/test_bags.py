"""ROS 2 bags (issue 22): every bag is read back with an independent decoder (mcap +
mcap-ros2-support), not with the rosbags that wrote it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

import armature as am

pytest.importorskip("rosbags")
mcap_reader = pytest.importorskip("mcap.reader")
mcap_decoder = pytest.importorskip("mcap_ros2.decoder")

PARK = np.array([0.0, 0.7854, 3.1416, 0.0, 0.7854, 0.0])
RATE = 500.0


def decode(bag: Path) -> dict[str, list[tuple[int, object]]]:
    """Every message of a bag by topic, as (log time ns, decoded message), in time order."""
    files = [bag] if bag.suffix == ".mcap" else sorted(bag.glob("*.mcap"))
    out: dict[str, list[tuple[int, object]]] = {}
    for f in files:
        with open(f, "rb") as fh:
            reader = mcap_reader.make_reader(fh, decoder_factories=[mcap_decoder.DecoderFactory()])
            for _schema, channel, message, msg in reader.iter_decoded_messages(log_time_order=True):
                out.setdefault(channel.topic, []).append((message.log_time, msg))
    return out


def schemas(bag: Path) -> dict[str, str]:
    with open(next(bag.glob("*.mcap")), "rb") as fh:
        summary = mcap_reader.make_reader(fh).get_summary()
    assert summary is not None
    return {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}


def ns(t: float) -> int:
    return int(round(t * 1e9))


def compose(tfs: list, frame: str) -> np.ndarray:
    """world -> frame from (parent, child, T) edges."""
    parent = {c: (p, T) for p, c, T in tfs}
    T = np.eye(4)
    while frame != "world":
        p, A = parent[frame]
        T = A @ T
        frame = p
    return T


def edge(ts) -> tuple[str, str, np.ndarray]:
    from armature.ros._messages import quat_to_matrix

    tr, rot = ts.transform.translation, ts.transform.rotation
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix(rot.x, rot.y, rot.z, rot.w)
    T[:3, 3] = tr.x, tr.y, tr.z
    return ts.header.frame_id, ts.child_frame_id, T


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """One recorded run: two joint motions, an estop and reset, a scene, a moved base."""
    path = tmp_path_factory.mktemp("bags") / "run"
    robot = am.models.puma560()
    scene = am.Scene(robot)
    scene.add_box(
        "table",
        [0.5, 0.5, 0.05],
        am.spatial.transl(0.6, 0.0, -0.4)
        if hasattr(am.spatial, "transl")
        else _transl(0.6, 0.0, -0.4),
    )
    base = _transl(0.1, -0.2, 0.3)
    tool = _transl(0.0, 0.0, 0.1)
    with am.Controller(rate=RATE, clock="sim", response_timeout=5.0, record=path) as ctl:
        arm = ctl.attach(robot, name="puma", q0=PARK, base=base, tool=tool, scene=scene)
        q1 = PARK + np.array([0.3, -0.2, -0.2, 0.4, 0.2, -0.3])
        arm.movej(q1)
        arm.wait()
        arm.movej(PARK)
        arm.wait()
        # changed in place, not assigned again: the bag gets the scene anew
        scene.add_sphere("ball", 0.05, _transl(0.0, 1.5, 0.0))
        ctl.estop()
        ctl.sleep(0.05)
        ctl.reset()
        ctl.sleep(0.1)
        log = arm.log()
        pose = arm.pose
        rec = ctl._recorder
    return {
        "path": path,
        "robot": robot,
        "log": log,
        "pose": pose,
        "q1": q1,
        "base": base,
        "tool": tool,
        "bytes": rec.bytes_written,
        "msgs": decode(path),
    }


def _transl(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = x, y, z
    return T


def test_topics_and_types(run):
    types = schemas(run["path"])
    assert types == {
        "/puma/joint_states": "sensor_msgs/msg/JointState",
        "/puma/joint_commands": "trajectory_msgs/msg/JointTrajectory",
        "/puma/robot_description": "std_msgs/msg/String",
        "/puma/planned_trajectory": "trajectory_msgs/msg/JointTrajectory",
        "/puma/events": "diagnostic_msgs/msg/DiagnosticArray",
        "/puma/scene": "visualization_msgs/msg/MarkerArray",
        "/tf": "tf2_msgs/msg/TFMessage",
        "/tf_static": "tf2_msgs/msg/TFMessage",
    }
    meta = yaml.safe_load((run["path"] / "metadata.yaml").read_text())[
        "rosbag2_bagfile_information"
    ]
    assert meta["storage_identifier"] == "mcap"
    by = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    for topic in ("/puma/robot_description", "/tf_static", "/puma/scene"):
        qos = by[topic]["topic_metadata"]["offered_qos_profiles"]
        assert qos[0]["durability"] == "transient_local", topic
    for topic, items in run["msgs"].items():
        assert by[topic]["message_count"] == len(items), topic


def test_joint_states_and_commands_equal_the_log(run):
    log, msgs, robot = run["log"], run["msgs"], run["robot"]
    n = log.t.size
    js, jc = msgs["/puma/joint_states"], msgs["/puma/joint_commands"]
    # the bag holds the whole run: the log's cycles, then the closing cycles
    assert len(js) == len(jc) >= n
    names = list(robot.joint_names)
    for k in range(n):
        lt, m = js[k]
        assert list(m.name) == names
        assert np.array_equal(np.array(m.position), log.q_measured[k])
        assert len(m.velocity) == robot.dof and len(m.effort) == 0
        stamp = m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
        assert stamp == lt and abs(stamp - ns(log.t[k] - 1 / RATE)) <= 1
        lt, c = jc[k]
        p = c.points[0]
        assert list(c.joint_names) == names and len(c.points) == 1
        assert np.array_equal(np.array(p.positions), log.q[k])
        assert np.array_equal(np.array(p.velocities), log.qd[k])
        assert np.array_equal(np.array(p.accelerations), log.qdd[k])
        assert abs(lt - ns(log.t[k])) <= 1
    steps = np.diff([t for t, _ in jc[:n]])
    assert np.all(np.abs(steps - 1e9 / RATE) <= 1)


def test_read_log_equals_the_log(run):
    log = run["log"]
    back = am.ros.read_log(run["path"], "puma")
    n = log.t.size
    assert back.t.size >= n
    assert np.abs(back.t[:n] - log.t).max() < 1e-9
    for f in ("q", "qd", "qdd", "q_measured", "state"):
        assert np.array_equal(getattr(back, f)[:n], getattr(log, f)), f


def test_tf_tree_composes_to_the_pose(run):
    msgs, robot = run["msgs"], run["robot"]
    static = [edge(ts) for ts in msgs["/tf_static"][-1][1].transforms]
    assert ("world", "puma/link0") == static[0][:2]
    assert np.allclose(static[0][2], run["base"])
    last = [edge(ts) for ts in msgs["/tf"][-1][1].transforms]
    T = compose(static + last, "puma/tcp")
    assert np.allclose(T, run["pose"], atol=1e-9)
    # any /tf message: the pose of the joint state with its stamp
    states = {t: m for t, m in msgs["/puma/joint_states"]}
    k_every = int(np.ceil(RATE / 100))
    tf = msgs["/tf"]
    assert abs(len(tf) - len(states) / k_every) <= 1
    for t, m in tf[:: max(1, len(tf) // 7)]:
        q = np.array(states[t].position)
        T = compose(static + [edge(ts) for ts in m.transforms], "puma/tcp")
        assert np.allclose(T, run["base"] @ robot.fk(q) @ run["tool"], atol=1e-9)


def test_robot_description_is_the_urdf_with_prefixed_links(run):
    ((_, m),) = run["msgs"]["/puma/robot_description"]
    r = am.Robot.from_urdf_string(m.data) if hasattr(am.Robot, "from_urdf_string") else None
    assert '<link name="puma/link0"' in m.data
    assert "joint1" in m.data and "puma/joint1" not in m.data
    if r is not None:
        q = PARK + 0.1
        assert np.allclose(r.fk(q), run["robot"].fk(q), atol=1e-12)


def test_planned_trajectories_and_read_trajectory(run):
    robot, log = run["robot"], run["log"]
    plans = run["msgs"]["/puma/planned_trajectory"]
    assert len(plans) == 2
    t0, m = plans[0]
    start = np.array(m.points[0].positions)
    assert np.allclose(start, PARK, atol=1e-6)
    assert np.allclose(np.array(m.points[-1].positions), run["q1"], atol=1e-9)
    k = int(np.argmin(np.abs(log.t - t0 / 1e9)))
    assert np.array_equal(start, log.q[k])
    traj = am.ros.read_trajectory(run["path"], "/puma/planned_trajectory", robot)
    assert traj.limits is not None and traj.robot is robot
    lim, _ = am.trajectory.resolve_limits(robot)
    assert np.array_equal(traj.limits.velocity, lim.velocity)
    assert np.allclose(traj.position(traj.duration), run["q1"], atol=1e-9)
    back = am.ros.read_trajectory(run["path"], "/puma/planned_trajectory", robot, index=1)
    assert np.allclose(back.position(back.duration), PARK, atol=1e-6)
    # a JointState stream is a trajectory too
    js = am.ros.read_trajectory(run["path"], "/puma/joint_states", robot, check=False)
    assert js.profile == "rosbag-cubic"


def test_events(run):
    ev = run["msgs"]["/puma/events"]
    names = [m.status[0].name for _, m in ev]
    text = [m.status[0].message for _, m in ev]
    assert names.count("puma/segment") == 4  # two starts, two ends
    assert any("estop" in s for s in text)
    states = [m.status[0].values[0].value for _, m in ev if m.status[0].name == "puma/state"]
    assert "estopped" in states and states[-1] in ("idle", "stopping")


def test_scene_markers(run):
    (t0, m), (t1, m1) = run["msgs"]["/puma/scene"]  # attached; then changed in place
    assert t1 > t0 and [k.ns for k in m1.markers] == ["table", "ball"]
    assert len(m.markers) == 1
    mk = m.markers[0]
    assert mk.type == 1 and mk.ns == "table" and mk.header.frame_id == "puma/link0"
    assert np.allclose([mk.scale.x, mk.scale.y, mk.scale.z], [0.5, 0.5, 0.05])
    assert np.allclose([mk.pose.position.x, mk.pose.position.z], [0.6, -0.4])


def test_a_held_object_is_a_marker_in_its_links_frame():
    from armature.ros._messages import scene_markers

    robot = am.models.puma560()
    sc = am.Scene(robot)
    sc.add_sphere("part", 0.03, _transl(0.4, 0.0, 0.2))
    sc.add_box("table", [0.5, 0.5, 0.05], _transl(0.6, 0.0, -0.4))
    q = np.zeros(robot.dof)
    T6 = robot.fk_all(q)["link6"]
    sc.attach("part", "link6", q)
    items = scene_markers(sc, "puma/link0", np.eye(4), link_frame=lambda k: f"puma/{k}")
    (part,) = [it for it in items if it["ns"] == "part"]
    assert part["frame"] == "puma/link6" and part["type"] == 2
    np.testing.assert_allclose(T6 @ part["pose"], _transl(0.4, 0.0, 0.2), atol=1e-12)
    assert [it["frame"] for it in items if it["ns"] == "table"] == ["puma/link0"]


def test_scene_markers_are_one_state_of_a_scene_edited_meanwhile(monkeypatch):
    # the recorder's thread writes the markers while the user's program edits the scene:
    # an object removed between listing and reading it stopped the whole recording
    import threading

    from armature.collision import Scene
    from armature.ros._messages import scene_markers

    sc = am.Scene(am.models.puma560())
    sc.add_sphere("ball", 0.03, _transl(0.4, 0.0, 0.2))
    sc.add_box("table", [0.5, 0.5, 0.05], _transl(0.6, 0.0, -0.4))
    real, edits = Scene.shapes, []

    def shapes_with_an_edit(self, name):
        if not edits:
            edits.append(th := threading.Thread(target=sc.remove, args=("table",)))
            th.start()
            th.join(0.3)  # an unlocked edit is done by now; a locked one waits
        return real(self, name)

    monkeypatch.setattr(Scene, "shapes", shapes_with_an_edit)
    items = scene_markers(sc, "puma/link0", np.eye(4))
    edits[0].join()
    assert [it["ns"] for it in items] == ["ball", "table"]  # as it was when listed
    assert [it["ns"] for it in scene_markers(sc, "puma/link0", np.eye(4))] == ["ball"]


def test_bytes_per_second(run):
    seconds = run["log"].t[-1]
    rate = run["bytes"] / seconds
    print(f"recording: {rate / 1e3:.0f} kB/s of messages at {RATE:g} Hz (puma, 6 joints)")
    assert rate < 1e6


def test_fast_messages_equal_the_type_store():
    from armature.ros._messages import FastMsgs, Msgs

    m = Msgs()
    names = ["a", "bb", "ccc"]
    f = FastMsgs(names, [("p/x", "p/y"), ("p/y", "p/zz")])
    q, qd, tau = np.array([1.0, -2.0, 3.5]), np.array([0.1, 0.2, 0.3]), np.array([4.0, 5, 6])
    t = 1_234_567_891_011
    assert f.joint_state(t, q, qd, None) == m.joint_state(t, names, q, qd)
    assert f.joint_state(t, q, qd, tau) == m.joint_state(t, names, q, qd, tau)
    assert f.command(t, q, qd, tau) == m.trajectory(
        t, names, np.zeros(1), q[None], qd[None], tau[None]
    )
    X = np.arange(14.0).reshape(2, 7)
    items = [
        m.transform(t, "p/x", "p/y", _xyz(X[0]), X[0, 3:]),
        m.transform(t, "p/y", "p/zz", _xyz(X[1]), X[1, 3:]),
    ]
    assert f.transforms(t, X) == m.tf(items)


def _xyz(x: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = x[:3]
    return T


JT_SCHEMA = """std_msgs/Header header
string[] joint_names
JointTrajectoryPoint[] points
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: trajectory_msgs/JointTrajectoryPoint
float64[] positions
float64[] velocities
float64[] accelerations
float64[] effort
builtin_interfaces/Duration time_from_start
================================================================================
MSG: builtin_interfaces/Duration
int32 sec
uint32 nanosec"""


def other_tool_bag(path: Path, traj, names, hz=100.0) -> Path:
    """A bare .mcap of one JointTrajectory written by mcap-ros2-support's writer."""
    from mcap_ros2.writer import Writer

    t, q, qd, qdd = traj.at_rate(hz)
    tn = np.round(t * 1e9).astype(np.int64)
    msg = {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
        "joint_names": list(names),
        "points": [
            {
                "positions": q[k].tolist(),
                "velocities": qd[k].tolist(),
                "accelerations": qdd[k].tolist(),
                "effort": [],
                "time_from_start": {"sec": int(tn[k] // 10**9), "nanosec": int(tn[k] % 10**9)},
            }
            for k in range(t.size)
        ],
    }
    with open(path, "wb") as fh:
        w = Writer(fh)
        schema = w.register_msgdef("trajectory_msgs/msg/JointTrajectory", JT_SCHEMA)
        w.write_message("/traj", schema, msg, log_time=0, publish_time=0)
        w.finish()
    return path


def test_other_tool_bag_and_to_rosbag_read_back_the_same(tmp_path):
    robot = am.models.panda()
    qa = (robot.lower + robot.upper) / 2
    traj = am.plan_joint(robot, qa, qa + 0.4, profile="jerk")
    a = am.ros.read_trajectory(
        other_tool_bag(tmp_path / "x.mcap", traj, robot.joint_names), "/traj", robot
    )
    bag = traj.to_rosbag(tmp_path / "mine", robot, topic="/traj")
    b = am.ros.read_trajectory(bag, "/traj", robot)
    assert np.array_equal(a.breaks, b.breaks) and np.array_equal(a.coefs, b.coefs)
    ts = np.linspace(0, traj.duration, 257)
    tk, qk, _, _ = traj.at_rate(100.0)
    assert np.abs(a.position(tk) - qk).max() < 1e-12  # exact at the points
    assert np.abs(a.position(ts) - traj.position(ts)).max() < 5e-5  # close between them
    assert np.abs(a.velocity(ts) - traj.velocity(ts)).max() < 1e-2
    # the bag an independent decoder sees: the trajectory, the robot, its states and TF
    msgs = decode(bag)
    assert {"/traj", "/panda/robot_description", "/panda/joint_states", "/tf", "/tf_static"} <= set(
        msgs
    )
    # a trajectory faster than the robot's limits: refused, naming the point and the joint
    fast = am.plan_joint(
        robot,
        qa,
        qa + 0.4,
        profile="jerk",
        v_max=10 * robot.velocity_limits,
        a_max=10 * robot.acceleration_limits,
        j_max=10 * robot.jerk_limits,
    )
    with pytest.raises(am.LimitError, match="/traj point"):
        am.ros.read_trajectory(
            other_tool_bag(tmp_path / "f.mcap", fast, robot.joint_names), "/traj", robot
        )
    # joint names in another order are taken by name
    perm = list(reversed(robot.joint_names))
    rev = traj.replace(coefs=traj.coefs[:, :, ::-1], joint_names=tuple(perm))
    c = am.ros.read_trajectory(other_tool_bag(tmp_path / "r.mcap", rev, perm), "/traj", robot)
    assert np.allclose(c.coefs, a.coefs)


def test_bad_input(tmp_path, run):
    robot = am.models.puma560()
    text = tmp_path / "notes.txt"
    text.write_text("hello")
    with pytest.raises(am.BagError, match="not a readable ROS 2 bag"):
        am.ros.read_trajectory(text, "/traj")
    with pytest.raises(am.BagError, match="no such bag"):
        am.ros.read_trajectory(tmp_path / "nothing", "/traj")
    with pytest.raises(am.BagError) as e:
        am.ros.read_trajectory(run["path"], "/puma/nope")
    assert e.value.topic == "/puma/nope" and "its topics" in str(e.value)
    with pytest.raises(am.BagError) as e:
        am.ros.read_trajectory(run["path"], "/tf")
    assert e.value.topic == "/tf" and "tf2_msgs/msg/TFMessage" in str(e.value)
    with pytest.raises(am.BagError) as e:
        am.ros.read_trajectory(run["path"], "/puma/planned_trajectory", am.models.panda())
    assert e.value.field == "joint_names" and "panda" in str(e.value)
    with pytest.raises(am.BagError) as e:
        am.ros.read_trajectory(run["path"], "/puma/planned_trajectory", robot, index=5)
    with pytest.raises(am.BagError) as e:
        am.ros.read_log(run["path"], "ur5")
    assert e.value.topic == "/ur5/joint_commands"
    with pytest.raises(am.BagError, match="exists already"):
        am.Controller(record=run["path"])
    assert issubclass(am.BagError, am.ArmatureError)


def test_a_run_longer_than_the_log_is_recorded_whole(tmp_path):
    path = tmp_path / "long"
    with am.Controller(rate=RATE, clock="sim", response_timeout=5.0, record=path) as ctl:
        arm = ctl.attach(am.models.puma560(), name="p", q0=PARK, log_seconds=0.2)
        arm.movej(PARK + 0.3)
        arm.wait()
        log = arm.log()
    back = am.ros.read_log(path, "p")
    n = log.t.size
    assert back.t.size > 2 * n
    # the log's window is the bag's rows that end where the log ends
    k = int(np.argmin(np.abs(back.t - log.t[-1])))
    assert np.array_equal(back.q[k - n + 1 : k + 1], log.q)
    assert np.array_equal(back.q_measured[k - n + 1 : k + 1], log.q_measured)
    assert np.allclose(np.diff(back.t), 1 / RATE, atol=1e-9)


def test_cli_record(tmp_path, monkeypatch):
    from armature.cli import main

    prog = tmp_path / "prog.py"
    prog.write_text(
        "import armature as am, numpy as np\n"
        "with am.Controller(rate=250, clock='sim') as ctl:\n"
        "    arm = ctl.attach(am.models.puma560(), name='p', q0=np.zeros(6))\n"
        "    arm.movej(np.full(6, 0.1)); arm.wait()\n"
    )
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--record", "bag", str(prog)]) == 0
    msgs = decode(tmp_path / "bag")
    assert len(msgs["/p/joint_states"]) == len(msgs["/p/joint_commands"]) > 10
    from armature.ros import _recorder

    assert _recorder._DEFAULT[0] is None


def test_a_crash_loses_at_most_the_last_second(tmp_path):
    """What is on disk mid-run, before the bag is closed, reads as far as the last flush."""
    import shutil
    import time

    from mcap.records import Message
    from mcap.stream_reader import StreamReader

    path = tmp_path / "crash"
    with am.Controller(rate=RATE, clock="sim", response_timeout=5.0, record=path) as ctl:
        arm = ctl.attach(am.models.puma560(), name="p", q0=PARK)
        arm.movej(PARK + 0.2)
        arm.wait()
        t_run = ctl.time
        time.sleep(1.5)  # [wall] the recorder flushes every second
        shutil.copytree(path, tmp_path / "copy")  # what a crash would leave
    meta = yaml.safe_load((tmp_path / "copy" / "metadata.yaml").read_text())
    assert meta["rosbag2_bagfile_information"]["message_count"] > 0
    times = []
    with open(tmp_path / "copy" / "crash.mcap", "rb") as fh:
        try:
            for rec in StreamReader(fh).records:
                if isinstance(rec, Message):
                    times.append(rec.log_time)
        except Exception:  # noqa: BLE001 - the file ends without its summary
            pass
    # every cycle simulated before the copy is on disk (the simulated loop was waiting)
    assert max(times) >= ns(t_run) - ns(1 / RATE)


def test_a_read_back_plan_plays(tmp_path, run):
    robot = run["robot"]
    traj = am.ros.read_trajectory(run["path"], "/puma/planned_trajectory", robot)
    with am.Controller(rate=RATE, clock="sim", response_timeout=5.0) as ctl:
        arm = ctl.attach(robot, name="puma", q0=traj.position(0.0))
        arm.play(traj)
        arm.wait()
        assert np.allclose(arm.q_commanded, run["q1"], atol=1e-9)


def test_set_tool_reaches_the_bag(tmp_path):
    """A tool set mid-program: /tf_static again, stamped when the tool came into use."""
    path = tmp_path / "tool"
    robot = am.models.puma560()
    tool1, tool2 = _transl(0.0, 0.0, 0.1), _transl(0.02, -0.01, 0.25)
    tool2[:3, :3] = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    q1 = PARK + np.array([0.2, -0.1, 0.1, 0.3, -0.2, 0.2])
    with am.Controller(rate=RATE, clock="sim", response_timeout=5.0, record=path) as ctl:
        arm = ctl.attach(robot, name="puma", q0=PARK, tool=tool1)
        arm.movej(q1)
        arm.set_tool(tool2)  # for the motion queued after it; the running one keeps tool1
        arm.movej(PARK)
        arm.wait()
        log, pose = arm.log(), arm.pose
    msgs = decode(path)
    statics = msgs["/tf_static"]
    assert len(statics) == 2
    starts = [t for t, m in msgs["/puma/events"] if "started" in m.status[0].message]
    assert len(starts) == 2
    assert statics[1][0] == starts[1]  # written when the second motion started
    states = {t: np.array(m.position) for t, m in msgs["/puma/joint_states"]}
    for k, (tool, (t0, m0)) in enumerate(zip((tool1, tool2), statics, strict=True)):
        static = [edge(ts) for ts in m0.transforms]
        later = [
            (t, m)
            for t, m in msgs["/tf"]
            if t >= t0 and (k == 1 or t < statics[1][0]) and t in states
        ]
        assert later
        for t, m in later[:: max(1, len(later) // 5)]:
            T = compose(static + [edge(ts) for ts in m.transforms], "puma/tcp")
            assert np.allclose(T, robot.fk(states[t]) @ tool, atol=1e-9)
    assert np.allclose(robot.fk(log.q[-1]) @ tool2, pose, atol=1e-12)
