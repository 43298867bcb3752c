"""What a viewer draws, as rclpy and rosbags read it: the arena, the trial's path, the robot."""
import json
import math
from pathlib import Path as FilePath

import pytest
from hypothesis import given, strategies as st
from nav_msgs.msg import Path
from rclpy.serialization import deserialize_message
from rosbags.highlevel import AnyReader
from visualization_msgs.msg import Marker, MarkerArray

from sim_node.scenario import Circle, load_scenario, shipped_scenarios
from sim_node.sensors import beam_segments_px
from snn_nav.wire import markers

ROOT = FilePath(__file__).resolve().parents[1]

def metres(point_px):
    return pytest.approx((point_px[0] / 100.0, point_px[1] / 100.0), abs=1e-12)


@pytest.mark.parametrize('name', shipped_scenarios())
def test_the_scenario_markers_draw_every_part_of_the_arena_in_metres(name):
    scenario = load_scenario(name)
    array = deserialize_message(markers.scenario_markers_cdr(scenario), MarkerArray)
    by_ns = {}
    for marker in array.markers:
        assert marker.header.frame_id == 'odom' and marker.action == Marker.ADD
        by_ns.setdefault(marker.ns, []).append(marker)
    walls, = by_ns['walls']
    assert walls.type == Marker.LINE_STRIP
    assert [(p.x, p.y) for p in walls.points] == [
        (0.0, 0.0), (scenario.width_px / 100, 0.0), (scenario.width_px / 100,
                                                     scenario.height_px / 100),
        (0.0, scenario.height_px / 100), (0.0, 0.0)]
    assert [m.id for m in by_ns['obstacles']] == list(range(len(scenario.obstacles)))
    for marker, obstacle in zip(by_ns['obstacles'], scenario.obstacles):
        if isinstance(obstacle, Circle):
            assert marker.type == Marker.CYLINDER
            assert (marker.pose.position.x, marker.pose.position.y) == metres(obstacle.center_px)
            assert marker.scale.x == pytest.approx(obstacle.radius_px / 50.0)
        else:               # a prism: its top face is the polygon, raised
            assert marker.type == Marker.TRIANGLE_LIST and len(marker.points) % 3 == 0
            top = {(round(p.x, 9), round(p.y, 9)) for p in marker.points
                   if p.z == markers.OBSTACLE_HEIGHT_M}
            assert top == {(round(x / 100, 9), round(y / 100, 9))
                           for x, y in obstacle.vertices_px}
    target, = by_ns['target']
    assert {(round(p.x, 9), round(p.y, 9)) for p in target.points} == {
        (round(x / 100, 9), round(y / 100, 9)) for x, y in scenario.target.vertices_px}
    for ring, circle in zip(by_ns['start_circles'], scenario.start_circles, strict=True):
        assert ring.type == Marker.LINE_STRIP and ring.points[0] == ring.points[-1]
        assert all(math.hypot(p.x - circle.x_px / 100, p.y - circle.y_px / 100)
                   == pytest.approx(circle.radius_px / 100) for p in ring.points)


ranges_px = st.lists(st.one_of(st.floats(0.0, 299.9), st.just(300.0)), min_size=5, max_size=5)


@given(st.floats(20, 780), st.floats(20, 580), st.floats(-10.0, 10.0), ranges_px,
       st.integers(0, 10**12))
def test_the_robot_markers_put_the_body_and_beams_where_the_robot_reads(x_px, y_px, heading,
                                                                       ranges, stamp_ns):
    """Written once and rewritten per step: every field a step changes reads back."""
    robot = markers.RobotMarkers(10.0)
    robot.cdr((1.0, 2.0, 3.0), [1.0] * 5, 5)           # a step before: nothing carries over
    body, heading_arrow, beams = deserialize_message(
        robot.cdr((x_px, y_px, heading), ranges, stamp_ns), MarkerArray).markers
    for marker in (body, heading_arrow, beams):
        stamp = marker.header.stamp
        assert stamp.sec * 10**9 + stamp.nanosec == stamp_ns
    for marker in (body, heading_arrow):
        assert (marker.pose.position.x, marker.pose.position.y) == metres((x_px, y_px))
        q = marker.pose.orientation
        assert math.remainder(2 * math.atan2(q.z, q.w) - heading, 2 * math.pi) == \
            pytest.approx(0.0, abs=1e-9)
    assert (body.type, body.scale.x, heading_arrow.type) == (Marker.CYLINDER, 0.2, Marker.ARROW)
    assert beams.type == Marker.LINE_LIST
    segments = beam_segments_px(x_px, y_px, heading, ranges, 10.0)
    assert [(p.x, p.y) for p in beams.points] == [
        metres(end) for segment in segments for end in segment]
    echo = [c.r == markers.ECHO_COLOUR[0] for c in beams.colors[::2]]
    assert echo == [r < 300.0 for r in ranges]


def test_the_path_grows_by_one_pose_a_step_and_starts_again_with_each_trial():
    path = markers.TrialPath()
    for k in range(3):
        path.add((100.0 + 15.0 * k, 200.0, 0.5 * k), k * 10**9)
    message = deserialize_message(path.cdr(2 * 10**9), Path)
    assert (message.header.frame_id, message.header.stamp.sec) == ('odom', 2)
    assert [(p.header.stamp.sec, p.pose.position.x, p.pose.position.y) for p in message.poses] \
        == [(0, 1.0, 2.0), (1, 1.15, 2.0), (2, 1.3, 2.0)]
    assert message.poses[2].pose.orientation.z == pytest.approx(math.sin(0.5))
    path.begin()
    path.add((5.0, 6.0, 0.0), 7 * 10**9)
    message = deserialize_message(path.cdr(7 * 10**9), Path)
    assert [(p.pose.position.x, p.pose.position.y) for p in message.poses] == [(0.05, 0.06)]


def test_the_sample_bag_holds_what_a_viewer_draws_as_rosbags_reads_it():
    """bags/sample.mcap, recorded by the launcher: the arena once, and each step's path and
    robot, which agree with the run's own result.json and /odom."""
    sample = ROOT / 'bags' / 'sample.mcap'
    trials = json.loads(sample.with_suffix('.result.json').read_text())['trials']
    with AnyReader([sample]) as reader:
        def messages(topic):
            connections = [c for c in reader.connections if c.topic == topic]
            return [reader.deserialize(raw, c.msgtype)
                    for c, _, raw in reader.messages(connections=connections)]
        arena, = messages('/scenario/markers')
        paths, robots, odoms = (messages(t) for t in ('/trial/path', '/robot/markers', '/odom'))
    assert [m.ns for m in arena.markers].count('start_circles') == 2
    assert {m.header.frame_id for m in arena.markers} == {'odom'}
    ends = [path for path, after in zip(paths, paths[1:] + [None])
            if after is None or len(after.poses) < len(path.poses)]
    assert len(ends) == len(trials)                 # the path starts again with each trial
    for path, trial in zip(ends, trials):             # result.json rounds to 0.01 px
        assert [(p.pose.position.x * 100, p.pose.position.y * 100) for p in path.poses] == \
            [pytest.approx(tuple(point), abs=0.005) for point in trial['path']]
    pose_at = {(o.header.stamp.sec, o.header.stamp.nanosec): o.pose.pose for o in odoms}
    for robot in robots:
        body = robot.markers[0]
        pose = pose_at[body.header.stamp.sec, body.header.stamp.nanosec]
        assert (body.pose.position.x, body.pose.position.y, body.pose.orientation.z) == \
            pytest.approx((pose.position.x, pose.position.y, pose.orientation.z))
