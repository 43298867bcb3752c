"""The one observation type that flows from the world to every controller.

It is the wire format: readings are float32 in SI units (metres, radians), exactly
what LaserScan, Range and Vector3Stamped carry, so one process and the ROS stack
compute the same thing bit for bit. The core reasons in px (1 px = 1 cm) through
the `*_px` properties, which convert in float64 the same way on both paths.
"""
import math
from dataclasses import dataclass

import numpy as np

PX_PER_M = 100.0
# Bearings of the ultrasonic beams, right to left (REP 103: counter-clockwise positive).
ULTRASONIC_BEARINGS_DEG = (-90.0, -45.0, 0.0, 45.0, 90.0)
ULTRASONIC_RANGE_PX = 300.0
TARGET_RANGE_PX = 800.0


def target_region(bearing_rad):
    """Sector of the target around the heading (model.md section 2): 1 ahead, 2 right, 3 behind, 4 left.

    Sectors are 90 degrees wide, centred on those directions; a bearing exactly on a
    boundary (+-45, +-135 degrees) belongs to the side sector (2 or 4).
    """
    degrees = math.degrees(float(bearing_rad))
    degrees = (degrees + 180.0) % 360.0 - 180.0
    if -45.0 < degrees < 45.0:
        return 1
    if -135.0 <= degrees <= -45.0:
        return 2
    if 45.0 <= degrees <= 135.0:
        return 4
    return 3


@dataclass(frozen=True)
class Observation:
    """What the robot senses at one control step.

    ranges_m: five ultrasonic ranges, float32 metres, right to left (bearings -90..+90
        degrees); ULTRASONIC_RANGE_PX / 100 means no echo within range.
    target_distance_m: distance to the target, float32 metres, clipped to 8 m.
    target_bearing_rad: bearing of the target from the heading, float32, in [-pi, pi],
        counter-clockwise positive (positive: target on the left).
    """
    ranges_m: np.ndarray
    target_distance_m: np.float32
    target_bearing_rad: np.float32

    def __post_init__(self):
        ranges = np.array(self.ranges_m, dtype=np.float32)
        if ranges.shape != (len(ULTRASONIC_BEARINGS_DEG),):
            raise ValueError(f'ranges_m must hold {len(ULTRASONIC_BEARINGS_DEG)} beams, '
                             f'got shape {ranges.shape}')
        distance_m = np.float32(self.target_distance_m)
        bearing_rad = np.float32(self.target_bearing_rad)
        # math.isfinite per value: a step's observation is built on the controller's
        # path from the scan to the command, where np.isfinite costs 1-3 us a call.
        if not all(map(math.isfinite, (*ranges.tolist(), distance_m, bearing_rad))):
            raise ValueError(f'observation readings must be finite, got ranges_m={ranges}, '
                             f'target_distance_m={self.target_distance_m}, '
                             f'target_bearing_rad={self.target_bearing_rad}')
        ranges.setflags(write=False)
        object.__setattr__(self, 'ranges_m', ranges)
        object.__setattr__(self, 'target_distance_m', distance_m)
        object.__setattr__(self, 'target_bearing_rad', bearing_rad)

    @property
    def ranges_px(self):
        return self.ranges_m.astype(np.float64) * PX_PER_M

    @property
    def target_distance_px(self):
        return float(self.target_distance_m) * PX_PER_M

    @property
    def target_region(self):
        return target_region(self.target_bearing_rad)
