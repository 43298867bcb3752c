"""What a viewer draws (Foxglove, RViz): the arena, the trial's path, the robot and its beams.

One fixed frame for all of it, FIXED_FRAME = 'odom': the frame /odom already reports
in, which is the scenario's own (origin at the arena's bottom-left corner, x right,
y up, metres: 1 px = 1 cm). No tf2 message package exists as a wheel here, so nothing
could tell a viewer how a second frame ('map') relates to it; the sim's odometry is
exact, so `odom` is the map frame too. A viewer set to fixed frame `odom` draws
/scenario/markers, /trial/path, /robot/markers and /odom together, with no transform.

Built as CDR bytes (cdr.CdrWriter) like every other topic, and per step only what
changes: the scenario's MarkerArray is written once; the path appends one pose a step
and rewrites its stamp and length in place; the robot's MarkerArray has a fixed
layout, written once, whose stamps, poses, beam ends and beam colours each step
rewrites.
"""
import math
from typing import NamedTuple

from visualization_msgs.msg import Marker as MarkerType

from sim_node.observation import PX_PER_M, ULTRASONIC_RANGE_PX
from sim_node.scenario import Circle
from sim_node.sensors import beam_segments_px
from snn_nav.wire.cdr import (CdrWriter, rewrite_float32s, rewrite_float64s, rewrite_time,
                              rewrite_uint32)
from snn_nav.wire.messages import ODOM_FRAME, yaw_quaternion

FIXED_FRAME = ODOM_FRAME
OBSTACLE_HEIGHT_M = 0.2
BODY_HEIGHT_M = 0.1
WALL_WIDTH_M = 0.04
CIRCLE_WIDTH_M = 0.02
BEAM_WIDTH_M = 0.015
CIRCLE_SEGMENTS = 48
# RGBA, as matplotlib draws the same things (experiments.plots, bags.animation).
WALL_COLOUR = (0.0, 0.0, 0.0, 1.0)
OBSTACLE_COLOUR = (0.55, 0.55, 0.55, 1.0)
TARGET_COLOUR = (0.85, 0.1, 0.1, 1.0)
START_COLOUR = (0.0, 0.0, 1.0, 1.0)
ROBOT_COLOUR = (0.0, 0.6, 0.6, 1.0)
HEADING_COLOUR = (1.0, 1.0, 1.0, 1.0)
ECHO_COLOUR = (1.0, 0.5, 0.0, 1.0)
NO_ECHO_COLOUR = (0.6, 0.6, 0.6, 0.5)
_BEAMS = 5


class Marker(NamedTuple):
    """The fields of a visualization_msgs/Marker that this package sets (the rest are
    empty: no text, texture or mesh; lifetime 0, forever)."""
    ns: str
    id: int
    type: int
    position_m: tuple = (0.0, 0.0, 0.0)
    heading_rad: float = 0.0
    scale: tuple = (1.0, 1.0, 1.0)
    colour: tuple = (1.0, 1.0, 1.0, 1.0)
    points_m: tuple = ()
    colours: tuple = ()


class MarkerOffsets(NamedTuple):
    """Where a written marker's changing fields start (CdrWriter.mark)."""
    stamp: int
    pose: int
    points: int | None
    colours: int | None


def write_marker(writer, marker, stamp_ns):
    """Append one Marker (in FIXED_FRAME) to writer; its MarkerOffsets."""
    stamp_at = writer.mark(4)
    writer.header(stamp_ns, FIXED_FRAME).string(marker.ns)
    writer.int32(marker.id).int32(marker.type).int32(MarkerType.ADD)
    pose_at = writer.mark(8)
    writer.float64s(*marker.position_m, *yaw_quaternion(marker.heading_rad))
    writer.float64s(*marker.scale).float32s(*marker.colour)
    writer.time(0)                     # lifetime: a Duration, laid out as a Time
    writer.uint8(0)                    # frame_locked
    points_at = colours_at = None
    writer.uint32(len(marker.points_m))
    if marker.points_m:                # an empty sequence is its count alone: no padding
        points_at = writer.mark(8)
        writer.float64s(*(value for point in marker.points_m for value in point))
    writer.uint32(len(marker.colours))
    if marker.colours:
        colours_at = writer.mark(4)
        writer.float32s(*(value for colour in marker.colours for value in colour))
    writer.string('')                                  # texture_resource
    writer.header(0, '').string('').uint32(0)          # texture: an empty CompressedImage
    writer.uint32(0)                                   # uv_coordinates
    writer.string('').string('')                       # text, mesh_resource
    writer.string('').uint32(0)                        # mesh_file: filename, data
    writer.uint8(0)                                    # mesh_use_embedded_materials
    return MarkerOffsets(stamp_at, pose_at, points_at, colours_at)


def marker_array_cdr(markers, stamp_ns=0):
    """A visualization_msgs/MarkerArray of `markers`."""
    writer = CdrWriter().uint32(len(markers))
    for marker in markers:
        write_marker(writer, marker, stamp_ns)
    return writer.bytes()


def _metres(point_px, z_m=0.0):
    return point_px[0] / PX_PER_M, point_px[1] / PX_PER_M, z_m


def _ring_m(center_px, radius_px, z_m):
    """A closed polygon of CIRCLE_SEGMENTS around a circle, for a LINE_STRIP."""
    ring = [_metres((center_px[0] + radius_px * math.cos(angle),
                     center_px[1] + radius_px * math.sin(angle)), z_m)
            for angle in (2.0 * math.pi * k / CIRCLE_SEGMENTS for k in range(CIRCLE_SEGMENTS))]
    return tuple(ring + ring[:1])


def _prism_m(vertices_px, height_m):
    """The triangles (a TRIANGLE_LIST) of a convex polygon raised to height_m: its top
    face as a fan, and two triangles per side."""
    top = [_metres(vertex, height_m) for vertex in vertices_px]
    bottom = [_metres(vertex) for vertex in vertices_px]
    triangles = []
    for i in range(1, len(top) - 1):
        triangles += (top[0], top[i], top[i + 1])
    for i in range(len(top)):
        j = (i + 1) % len(top)
        triangles += (bottom[i], bottom[j], top[j], bottom[i], top[j], top[i])
    return tuple(triangles)


def _obstacle(index, obstacle):
    if isinstance(obstacle, Circle):
        diameter_m = 2.0 * obstacle.radius_px / PX_PER_M
        return Marker('obstacles', index, MarkerType.CYLINDER,
                      _metres(obstacle.center_px, OBSTACLE_HEIGHT_M / 2.0),
                      scale=(diameter_m, diameter_m, OBSTACLE_HEIGHT_M),
                      colour=OBSTACLE_COLOUR)
    return Marker('obstacles', index, MarkerType.TRIANGLE_LIST, colour=OBSTACLE_COLOUR,
                  points_m=_prism_m(obstacle.vertices_px, OBSTACLE_HEIGHT_M))


def scenario_markers(scenario):
    """The arena's markers: its walls, obstacles, target and start circles."""
    corners = ((0.0, 0.0), (scenario.width_px, 0.0), (scenario.width_px, scenario.height_px),
               (0.0, scenario.height_px), (0.0, 0.0))
    return [
        Marker('walls', 0, MarkerType.LINE_STRIP, scale=(WALL_WIDTH_M, 0.0, 0.0),
               colour=WALL_COLOUR, points_m=tuple(_metres(corner) for corner in corners)),
        *(_obstacle(index, obstacle) for index, obstacle in enumerate(scenario.obstacles)),
        Marker('target', 0, MarkerType.TRIANGLE_LIST, colour=TARGET_COLOUR,
               points_m=_prism_m(scenario.target.vertices_px, OBSTACLE_HEIGHT_M)),
        *(Marker('start_circles', index, MarkerType.LINE_STRIP,
                 scale=(CIRCLE_WIDTH_M, 0.0, 0.0), colour=START_COLOUR,
                 points_m=_ring_m((circle.x_px, circle.y_px), circle.radius_px, 0.0))
          for index, circle in enumerate(scenario.start_circles)),
    ]


def scenario_markers_cdr(scenario):
    """/scenario/markers: the arena as one MarkerArray (latched: it never changes)."""
    return marker_array_cdr(scenario_markers(scenario))


class RobotMarkers:
    """/robot/markers: the robot (a disc, and an arrow along its heading) and its five
    beams (a LINE_LIST from the rim to the echo, grey where there was none)."""

    def __init__(self, robot_radius_px):
        self.robot_radius_px = robot_radius_px
        diameter_m = 2.0 * robot_radius_px / PX_PER_M
        writer = CdrWriter().uint32(3)
        self._body, self._heading, self._beams = (write_marker(writer, marker, 0) for marker in (
            Marker('robot', 0, MarkerType.CYLINDER,
                   scale=(diameter_m, diameter_m, BODY_HEIGHT_M), colour=ROBOT_COLOUR),
            Marker('robot', 1, MarkerType.ARROW, scale=(diameter_m, 0.2 * diameter_m, 0.4 * diameter_m),
                   colour=HEADING_COLOUR),
            Marker('beams', 0, MarkerType.LINE_LIST, scale=(BEAM_WIDTH_M, 0.0, 0.0),
                   colour=ECHO_COLOUR, points_m=((0.0, 0.0, 0.0),) * 2 * _BEAMS,
                   colours=(ECHO_COLOUR,) * 2 * _BEAMS)))
        self._layout = writer.bytes()

    def cdr(self, pose_px, ranges_px, stamp_ns):
        """The MarkerArray of the robot at pose_px = (x_px, y_px, heading_rad), its beams
        reading ranges_px (right to left; ULTRASONIC_RANGE_PX: no echo)."""
        x_px, y_px, heading_rad = pose_px
        data = bytearray(self._layout)
        quaternion = yaw_quaternion(heading_rad)
        for offsets, z_m in ((self._body, BODY_HEIGHT_M / 2.0), (self._heading, BODY_HEIGHT_M),
                             (self._beams, None)):
            rewrite_time(data, offsets.stamp, stamp_ns)
            if z_m is not None:
                rewrite_float64s(data, offsets.pose, *_metres((x_px, y_px), z_m), *quaternion)
        ends, colours = [], []
        beam_z_m = BODY_HEIGHT_M / 2.0
        for (rim, end), range_px in zip(beam_segments_px(x_px, y_px, heading_rad, ranges_px,
                                                         self.robot_radius_px), ranges_px):
            ends += (*_metres(rim, beam_z_m), *_metres(end, beam_z_m))
            colours += (ECHO_COLOUR if range_px < ULTRASONIC_RANGE_PX else NO_ECHO_COLOUR) * 2
        rewrite_float64s(data, self._beams.points, *ends)
        rewrite_float32s(data, self._beams.colours, *colours)
        return bytes(data)


class TrialPath:
    """/trial/path: the nav_msgs/Path of the trial so far, one PoseStamped a step."""

    def __init__(self):
        self.begin()

    def begin(self):
        """A new trial: an empty path."""
        self._writer = CdrWriter()
        self._stamp_at = self._writer.mark(4)
        self._writer.header(0, FIXED_FRAME)
        self._length_at = self._writer.mark(4)
        self._writer.uint32(0)
        self.length = 0

    def add(self, pose_px, stamp_ns):
        """Append the pose (x_px, y_px, heading_rad) of the step stamped stamp_ns."""
        x_px, y_px, heading_rad = pose_px
        self._writer.header(stamp_ns, FIXED_FRAME)
        self._writer.float64s(*_metres((x_px, y_px)), *yaw_quaternion(heading_rad))
        self.length += 1

    def cdr(self, stamp_ns):
        """The path so far, stamped stamp_ns."""
        buffer = self._writer.buffer
        rewrite_time(buffer, self._stamp_at, stamp_ns)
        rewrite_uint32(buffer, self._length_at, self.length)
        return bytes(buffer)
