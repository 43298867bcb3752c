"""What the robot senses (model.md sections 1, 2): five ultrasonic ray casts, the target's distance
and bearing, packed as the float32 SI Observation every controller reads.

Choices: the ultrasonic sensors sit on the robot's rim, so a range is the free
distance from the body's edge (0 when touching); the target distance runs from the
robot's centre to the target's centre. Rays ignore the target (arena.RAY_FILTER).
"""
import math

import numpy as np

from sim_node.arena import RAY_FILTER
from sim_node.observation import (PX_PER_M, TARGET_RANGE_PX, ULTRASONIC_BEARINGS_DEG,
                                  ULTRASONIC_RANGE_PX, Observation)

# Unit vectors of the beams in the robot's frame (x ahead, y left), right to left.
BEAM_DIRECTIONS = tuple((math.cos(math.radians(b)), math.sin(math.radians(b)))
                        for b in ULTRASONIC_BEARINGS_DEG)


def beam_directions(heading_rad):
    """Unit vectors of the beams in the arena's frame, right to left, for this heading."""
    cos_h, sin_h = math.cos(heading_rad), math.sin(heading_rad)
    return [(cos_h * ahead - sin_h * left, sin_h * ahead + cos_h * left)
            for ahead, left in BEAM_DIRECTIONS]


def beam_segments_px(x_px, y_px, heading_rad, ranges_px, robot_radius_px):
    """Each beam as it was read, right to left: ((x, y) on the rim, (x, y) where it
    echoed, or where its range ends if it did not)."""
    segments = []
    for (dx, dy), range_px in zip(beam_directions(heading_rad), ranges_px):
        rim = (x_px + robot_radius_px * dx, y_px + robot_radius_px * dy)
        segments.append((rim, (rim[0] + range_px * dx, rim[1] + range_px * dy)))
    return segments


def wrap_angle_rad(angle_rad):
    """The same angle in (-pi, pi]."""
    wrapped = math.remainder(angle_rad, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped


class Sensors:
    """The sensor suite of a robot of radius robot_radius_px in one Arena."""

    def __init__(self, arena, robot_radius_px, range_px=ULTRASONIC_RANGE_PX,
                 target_range_px=TARGET_RANGE_PX):
        self.robot_radius_px = float(robot_radius_px)
        self.range_px = float(range_px)
        self.target_range_px = float(target_range_px)
        self.target_center_px = tuple(arena.target_shape.center_of_gravity)
        self._segment_query_first = arena.space.segment_query_first

    def ranges_px(self, x_px, y_px, heading_rad):
        """Free distance along each beam from the rim, right to left; range_px if no echo."""
        rim_px, reach_px = self.robot_radius_px, self.robot_radius_px + self.range_px
        ranges = []
        for dx, dy in beam_directions(heading_rad):
            hit = self._segment_query_first((x_px + rim_px * dx, y_px + rim_px * dy),
                                            (x_px + reach_px * dx, y_px + reach_px * dy),
                                            0.0, RAY_FILTER)
            ranges.append(self.range_px if hit is None else hit.alpha * self.range_px)
        return ranges

    def target_px_rad(self, x_px, y_px, heading_rad):
        """(distance clipped to target_range_px, bearing in (-pi, pi], CCW positive)."""
        dx, dy = self.target_center_px[0] - x_px, self.target_center_px[1] - y_px
        return (min(math.hypot(dx, dy), self.target_range_px),
                wrap_angle_rad(math.atan2(dy, dx) - heading_rad))

    def read(self, x_px, y_px, heading_rad):
        """The Observation at this pose: px -> m in float64, then float32."""
        distance_px, bearing_rad = self.target_px_rad(x_px, y_px, heading_rad)
        return Observation(np.array(self.ranges_px(x_px, y_px, heading_rad)) / PX_PER_M,
                           distance_px / PX_PER_M, bearing_rad)
