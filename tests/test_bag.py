"""ROS 2 bags: written by rosbags, read back by an independent reader (mcap's, with its ROS 2
decoder): topics, types, counts, monotone stamps, and the poses and commands of the run."""

import math

import nonholo as nh
import numpy as np
import pytest
from nonholo.bag import write_bag
from nonholo.nav import navigate
from nonholo.scenario import default_scenario

reader = pytest.importorskip("mcap.reader")
decoder = pytest.importorskip("mcap_ros2.decoder")
pytest.importorskip("rosbags")


def read(path):
    """{topic: (schema name, [(log time [ns], message)])} by mcap's reader."""
    out = {}
    with path.open("rb") as f:
        for schema, channel, message, decoded in reader.make_reader(
                f, decoder_factories=[decoder.DecoderFactory()]).iter_decoded_messages():
            out.setdefault(channel.topic, (schema.name, []))[1].append((message.log_time, decoded))
    return out


def yaw(q):
    return 2 * math.atan2(q.z, q.w)


@pytest.fixture(scope="module")
def navigation():
    return navigate(default_scenario())


def test_a_navigation_bag_reads_back_with_its_topics_types_and_states(navigation, tmp_path):
    path = write_bag(navigation, tmp_path / "bag")
    assert (tmp_path / "bag" / "metadata.yaml").exists() and path.suffix == ".mcap"
    topics = read(path)
    n = len(navigation.t)
    types = {topic: (schema, len(messages)) for topic, (schema, messages) in topics.items()}
    assert types["/odom"] == ("nav_msgs/msg/Odometry", n) and types["/odom/estimate"] == ("nav_msgs/msg/Odometry", n)
    assert types["/cmd_vel"] == ("geometry_msgs/msg/Twist", n) and types["/cmd_vel/applied"][1] == n
    assert types["/tf"] == ("tf2_msgs/msg/TFMessage", n)
    assert types["/plan"] == ("nav_msgs/msg/Path", len(navigation.plans)) and types["/plan/reason"][1] == len(navigation.plans)
    assert types["/map"] == ("nav_msgs/msg/OccupancyGrid", 2) and types["/map/inflated"][1] == 2  # start, the box at 8 s
    assert types["/obstacles"] == ("visualization_msgs/msg/MarkerArray", 1)
    tracking = sum(m == "track" for m in navigation.modes)
    assert types["/reference"] == ("geometry_msgs/msg/PoseStamped", tracking)
    changes = 1 + sum(a != b for a, b in zip(navigation.modes, navigation.modes[1:], strict=False))
    assert types["/mode"][1] == changes
    for _, messages in topics.values():
        stamps = [t for t, _ in messages]
        assert stamps == sorted(stamps)
    odom = topics["/odom"][1]
    assert [t for t, _ in odom] == [round(t * 1e9) for t in navigation.t]
    poses = np.array([(m.pose.pose.position.x, m.pose.pose.position.y, yaw(m.pose.pose.orientation),
                       m.twist.twist.linear.x) for _, m in odom])
    assert np.array_equal(poses[:, :2], navigation.states[:, :2]) and np.array_equal(poses[:, 3], navigation.states[:, 3])
    assert np.allclose(np.angle(np.exp(1j * (poses[:, 2] - navigation.states[:, 2]))), 0, atol=1e-12)
    commands = np.array([(m.linear.x, m.angular.z) for _, m in topics["/cmd_vel"][1]])
    assert np.array_equal(commands, navigation.commands)
    last = topics["/tf"][1][-1][1].transforms
    assert [(f.header.frame_id, f.child_frame_id) for f in last] == [("map", "odom"), ("odom", "base_link")]
    assert last[1].transform.translation.x == navigation.states[-1, 0]
    grid = topics["/map"][1][1][1]
    final = navigation.final_map.occupancy()
    assert (grid.info.width, grid.info.height) == final.shape[::-1]
    assert np.array_equal(np.asarray(grid.data, dtype=np.int8).reshape(final.shape), final), "the box is on the map"
    assert topics["/map"][1][1][0] == 8_000_000_000
    plan = topics["/plan"][1][0][1]
    assert plan.poses[0].pose.position.x == pytest.approx(navigation.plans[0].reference.sample(0.0).x[0])
    assert topics["/plan/reason"][1][1][1].data == navigation.plans[1].reason


def test_a_closed_loop_bag_has_the_run_topics(tmp_path):
    reference = nh.circle((0.0, 0.0), radius=1.5, speed=0.5)
    run = nh.simulate(nh.KanayamaTracker(reference), reference=reference, duration=5.0, input_noise=(0.02, 0.05))
    topics = read(write_bag(run, tmp_path / "bag"))
    assert set(topics) == {"/odom", "/odom/estimate", "/cmd_vel", "/cmd_vel/applied", "/tf", "/reference", "/mode"}
    measured = np.array([(m.pose.pose.position.x, m.pose.pose.position.y) for _, m in topics["/odom/estimate"][1]])
    assert np.array_equal(measured, run.measured[:, :2])
    reference_poses = np.array([(m.pose.position.x, m.pose.position.y) for _, m in topics["/reference"][1]])
    assert np.array_equal(reference_poses, np.column_stack([run.reference.x, run.reference.y]))
    with pytest.raises(FileExistsError, match="exists"):
        write_bag(run, tmp_path / "bag")
    write_bag(run, tmp_path / "bag", overwrite=True)


def test_an_mpc_runs_bag_reports_each_qp_on_diagnostics(tmp_path):
    reference = nh.line((0.0, 0.0, 0.0), length=2.0, speed=0.5)
    robot = nh.Robot(v_max=1.0, omega_max=2.0, a_max=1.0, omega_dot_max=4.0)
    run = nh.simulate(nh.MpcTracker(reference, robot=robot, horizon=20, max_iterations=10), reference=reference,
                      initial=(0.05, -0.05, 0.1, 0.0))
    schema, messages = read(write_bag(run, tmp_path / "bag"))["/diagnostics"]
    assert schema == "diagnostic_msgs/msg/DiagnosticArray" and len(messages) == len(run.t)
    assert [t for t, _ in messages] == [round(t * 1e9) for t in run.t]
    statuses = [message.status[0] for _, message in messages]
    assert [s.message for s in statuses] == list(run.solver_status)
    levels = [s.level for s in statuses]
    assert levels == [1 if failed else 0 for failed in run.solver_failed] and 0 in levels and 1 in levels
    assert [int(s.values[0].value) for s in statuses] == run.solver_iterations.tolist()


def test_every_stamp_is_the_runs_time_read_back_by_an_independent_reader(navigation, tmp_path):
    """Each message's header stamp (sec + nanosec) and log time are the run's time to the
    nanosecond, at whole seconds too, where t = 4.999999999999981 must not be stamped 4 s."""
    assert any(abs(t - round(t)) < 1e-9 and t != round(t) for t in navigation.t)  # times just below whole seconds
    topics = read(write_bag(navigation, tmp_path / "bag"))
    expected = [round(t * 1e9) for t in navigation.t]
    tracked = [round(t * 1e9) for t, mode in zip(navigation.t, navigation.modes, strict=True) if mode == "track"]

    def nanoseconds(stamp):
        assert 0 <= stamp.nanosec < 1_000_000_000
        return stamp.sec * 1_000_000_000 + stamp.nanosec

    for topic, times in (("/odom", expected), ("/odom/estimate", expected), ("/reference", tracked)):
        assert [nanoseconds(m.header.stamp) for _, m in topics[topic][1]] == times, topic
        assert [log for log, _ in topics[topic][1]] == times, topic
    for frame in (0, 1):
        assert [nanoseconds(m.transforms[frame].header.stamp) for _, m in topics["/tf"][1]] == expected


def test_a_run_past_the_latest_stamp_is_refused_by_name(tmp_path):
    run = nh.simulate(nh.PostureRegulator((1.0, 0.0, 0.0)), initial=(0, 0, 0, 0), period=1e10, duration=3e10)
    with pytest.raises(nh.InvalidInputError, match=r"cannot be stamped: a ROS 2 bag holds times in \[0, 2147483647\] s"):
        write_bag(run, tmp_path / "bag")
    assert not (tmp_path / "bag").exists()


@pytest.fixture
def short_run():
    return nh.simulate(nh.PostureRegulator((0.5, 0.0, 0.0)), initial=(0, 0, 0, 0), duration=0.5)


@pytest.mark.parametrize("path", ["", ".", "..", "./"])
def test_a_bag_never_replaces_the_working_folder(path, short_run, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "mine.txt").write_text("keep")
    with pytest.raises(nh.InvalidInputError, match=f"^path={path!r} must name a folder of its own$"):
        write_bag(short_run, path, overwrite=True)
    assert (tmp_path / "mine.txt").read_text() == "keep"


def test_a_bag_replaces_only_a_bag_it_wrote(short_run, tmp_path):
    bag = tmp_path / "bag"
    first = write_bag(short_run, bag)
    write_bag(short_run, bag, overwrite=True)  # an earlier bag: replaced, file by file
    assert sorted(p.name for p in bag.iterdir()) == sorted(["metadata.yaml", first.name])
    (bag / "notes.txt").write_text("keep")
    with pytest.raises(nh.InvalidInputError, match=r"holds files that are not a bag's \(notes.txt\)"):
        write_bag(short_run, bag, overwrite=True)
    assert (bag / "notes.txt").read_text() == "keep" and first.exists()


def test_a_bag_through_a_symbolic_link_or_onto_a_file_is_refused(short_run, tmp_path):
    target = tmp_path / "elsewhere"
    target.mkdir()
    (target / "keep.txt").write_text("keep")
    (tmp_path / "link").symlink_to(target)
    with pytest.raises(nh.InvalidInputError, match="is a symbolic link"):
        write_bag(short_run, tmp_path / "link", overwrite=True)
    (tmp_path / "file").write_text("keep")
    with pytest.raises(nh.InvalidInputError, match="is a file, not a bag's folder"):
        write_bag(short_run, tmp_path / "file", overwrite=True)
    assert (target / "keep.txt").read_text() == "keep" and (tmp_path / "file").read_text() == "keep"
