"""The test base's world: a rectangular room with circles and boxes, and a laser in it.

Written apart from sim_node on purpose (own geometry, own ray casting): the test base
stands for a robot that is not ours, so nothing it computes may agree with the
simulator by sharing its code.

World format (a YAML file or the same dict; SI units, REP 103: x forward/right on the
map, y left/up, angles counter-clockwise, world origin at the room's corner):

    name: lab                      # optional, for messages
    room: {size_m: [8.0, 6.0]}     # walls on x = 0, x = 8, y = 0, y = 6 (inside is free)
    obstacles:                     # optional
      - {type: circle, center_m: [6.3, 1.6], radius_m: 0.45}
      - {type: box, center_m: [5.2, 3.4], size_m: [0.3, 1.0]}              # axis-aligned
      - {type: box, center_m: [3.0, 2.0], size_m: [1.2, 0.3], yaw_rad: 0.6} # rotated

WORLDS holds two built in: 'lab' (8 m x 6 m, six obstacles of 0.5-1.2 m, a layout
unlike scenario 1's) and 'one_obstacle' (the same room, one box 1.8 m ahead of the
default start: for safety-stop tests). Both are free around the default start pose
(1.0, 3.0, 0.0).

Laser conventions (ScanLayout): beam i of n points at angle_min + i * angle_increment,
|angle_increment| = 2 pi / n. 'zero_to_2pi' starts at 0 (the LDS-01's layout),
'minus_pi_to_pi' at -pi; clockwise mirrors the angles (beam i at minus its
counter-clockwise angle, angle_increment < 0). No return (no_return): 0.0 writes 0.0
for every reading out of [range_min, range_max] (the LDS-01 driver); inf writes +inf
beyond range_max and -inf under range_min (REP 117).
"""
import math
from pathlib import Path

import numpy as np
import yaml

WORLDS = {
    'lab': {
        'name': 'lab',
        'room': {'size_m': [8.0, 6.0]},
        'obstacles': [
            {'type': 'box', 'center_m': [3.0, 2.0], 'size_m': [1.2, 0.3], 'yaw_rad': 0.6},
            {'type': 'circle', 'center_m': [3.4, 4.3], 'radius_m': 0.35},
            {'type': 'box', 'center_m': [5.2, 3.4], 'size_m': [0.3, 1.0]},
            {'type': 'circle', 'center_m': [6.3, 1.6], 'radius_m': 0.45},
            {'type': 'box', 'center_m': [6.4, 4.7], 'size_m': [0.8, 0.4], 'yaw_rad': -0.4},
            {'type': 'box', 'center_m': [1.6, 5.0], 'size_m': [0.5, 0.5]},
        ],
    },
    'one_obstacle': {
        'name': 'one_obstacle',
        'room': {'size_m': [8.0, 6.0]},
        'obstacles': [{'type': 'box', 'center_m': [3.0, 3.0], 'size_m': [0.4, 1.2]}],
    },
}

LAYOUTS = ('zero_to_2pi', 'minus_pi_to_pi')
NO_RETURNS = (0.0, math.inf)


def _numbers(value, count, where, what):
    """`value` as `count` finite floats, or a ValueError naming `where` and `what`."""
    try:
        numbers = [float(x) for x in (value if count > 1 else [value])]
    except (TypeError, ValueError):
        numbers = []
    if len(numbers) != count or not all(math.isfinite(x) for x in numbers):
        raise ValueError(f'{where}: {what} must be {count} finite number(s), got {value!r}')
    return numbers


class World:
    """Segments (the room's walls, the boxes' sides) and circles, with ray casting and
    the clearance of a point (distance to the nearest surface, < 0 inside one)."""

    def __init__(self, spec, source='world'):
        if not isinstance(spec, dict) or not isinstance(spec.get('room'), dict):
            raise ValueError(f'{source}: needs room: {{size_m: [x, y]}}')
        self.name = str(spec.get('name', source))
        width, height = _numbers(spec['room'].get('size_m'), 2, f'{source}: room', 'size_m')
        if width <= 0 or height <= 0:
            raise ValueError(f'{source}: room: size_m must be > 0, got {[width, height]}')
        self.size_m = (width, height)
        corners = [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)]
        segments = [(corners[i], corners[(i + 1) % 4]) for i in range(4)]
        self.boxes = []                      # (center, half sizes, yaw)
        circles = []
        for index, obstacle in enumerate(spec.get('obstacles') or []):
            where = f'{source}: obstacles[{index}]'
            kind = obstacle.get('type') if isinstance(obstacle, dict) else None
            if kind == 'circle':
                center = _numbers(obstacle.get('center_m'), 2, where, 'center_m')
                radius, = _numbers(obstacle.get('radius_m'), 1, where, 'radius_m')
                if radius <= 0:
                    raise ValueError(f'{where}: radius_m must be > 0, got {radius}')
                circles.append((*center, radius))
            elif kind == 'box':
                center = _numbers(obstacle.get('center_m'), 2, where, 'center_m')
                size = _numbers(obstacle.get('size_m'), 2, where, 'size_m')
                yaw, = _numbers(obstacle.get('yaw_rad', 0.0), 1, where, 'yaw_rad')
                if min(size) <= 0:
                    raise ValueError(f'{where}: size_m must be > 0, got {size}')
                self.boxes.append((np.array(center), np.array(size) / 2, yaw))
                box_corners = [self._box_point(center, size, yaw, sx, sy)
                               for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
                segments += [(box_corners[i], box_corners[(i + 1) % 4]) for i in range(4)]
            else:
                raise ValueError(f'{where}: type must be circle or box, got {kind!r}')
        self.segment_starts = np.array([start for start, _ in segments], dtype=float)
        self.segment_ends = np.array([end for _, end in segments], dtype=float)
        self.circles = np.array(circles, dtype=float).reshape(-1, 3)

    @staticmethod
    def _box_point(center, size, yaw, sign_x, sign_y):
        dx, dy = sign_x * size[0] / 2, sign_y * size[1] / 2
        return (center[0] + dx * math.cos(yaw) - dy * math.sin(yaw),
                center[1] + dx * math.sin(yaw) + dy * math.cos(yaw))

    def cast(self, x_m, y_m, angles_rad):
        """Distance from (x_m, y_m) along each world-frame angle to the first surface
        (inf where none: only outside the room)."""
        angles = np.asarray(angles_rad, dtype=float)
        dx, dy = np.cos(angles)[:, None], np.sin(angles)[:, None]
        # Segments: origin + s * d = start + t * (end - start), s >= 0, 0 <= t <= 1.
        ex, ey = (self.segment_ends - self.segment_starts).T
        px, py = (self.segment_starts - (x_m, y_m)).T
        denominator = dx * ey - dy * ex
        with np.errstate(divide='ignore', invalid='ignore'):
            s = (px * ey - py * ex) / denominator
            t = (px * dy - py * dx) / denominator
        hit = (denominator != 0) & (s >= 0) & (t >= 0) & (t <= 1)
        nearest = np.where(hit, s, np.inf).min(axis=1, initial=np.inf)
        # Circles: |origin + s * d - c|^2 = r^2, the smallest root s >= 0.
        fx, fy = x_m - self.circles[:, 0], y_m - self.circles[:, 1]
        b = dx * fx + dy * fy
        discriminant = b ** 2 - (fx ** 2 + fy ** 2 - self.circles[:, 2] ** 2)
        root = np.sqrt(np.maximum(discriminant, 0.0))
        near, far = -b - root, -b + root
        s = np.where(near >= 0, near, far)
        s = np.where((discriminant >= 0) & (s >= 0), s, np.inf)
        return np.minimum(nearest, s.min(axis=1, initial=np.inf))

    def clearance(self, x_m, y_m):
        """Distance from (x_m, y_m) to the nearest surface; negative inside an obstacle
        or outside the room."""
        width, height = self.size_m
        distances = [min(x_m, width - x_m, y_m, height - y_m)]
        for cx, cy, radius in self.circles:
            distances.append(math.hypot(x_m - cx, y_m - cy) - radius)
        for center, half, yaw in self.boxes:
            dx, dy = x_m - center[0], y_m - center[1]
            local = np.abs([dx * math.cos(yaw) + dy * math.sin(yaw),
                            -dx * math.sin(yaw) + dy * math.cos(yaw)]) - half
            outside = math.hypot(*np.maximum(local, 0.0))
            distances.append(outside if outside > 0 else float(local.max()))
        return min(distances)


def load_world(world):
    """World from a name of WORLDS or a YAML path; a ValueError naming the problem."""
    if world in WORLDS:
        return World(WORLDS[world], world)
    path = Path(world)
    if not path.is_file():
        raise ValueError(f'parameter world: {world!r} is neither one of {tuple(WORLDS)} '
                         f'nor a file')
    try:
        spec = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise ValueError(f'world {world}: not YAML ({error})') from None
    return World(spec, str(path))


class ScanLayout:
    """Beam angles and the encoding of readings of one LaserScan convention (above)."""

    def __init__(self, beam_count=360, layout='zero_to_2pi', clockwise=False,
                 no_return=0.0, range_min_m=0.12, range_max_m=3.5):
        if layout not in LAYOUTS:
            raise ValueError(f'parameter angle_layout must be one of {LAYOUTS}, got {layout!r}')
        if no_return not in NO_RETURNS:
            raise ValueError(f'parameter no_return must be one of {NO_RETURNS}, '
                             f'got {no_return!r}')
        if beam_count < 1 or not 0 <= range_min_m < range_max_m:
            raise ValueError(f'scan needs beam_count >= 1 and 0 <= range_min_m < range_max_m, '
                             f'got {beam_count}, {range_min_m}, {range_max_m}')
        sign = -1.0 if clockwise else 1.0
        step = 2 * math.pi / beam_count
        self.angle_min_rad = sign * (0.0 if layout == 'zero_to_2pi' else -math.pi)
        self.angle_increment_rad = sign * step
        self.angle_max_rad = self.angle_min_rad + (beam_count - 1) * self.angle_increment_rad
        self.angles_rad = self.angle_min_rad + np.arange(beam_count) * self.angle_increment_rad
        self.no_return = no_return
        self.range_min_m, self.range_max_m = range_min_m, range_max_m

    def ranges(self, world, x_m, y_m, yaw_rad, noise_m=0.0, rng=None):
        """The readings (float32) of a laser at (x_m, y_m) heading yaw_rad: true
        distances plus Gaussian noise of std noise_m (rng), encoded per no_return."""
        distances = world.cast(x_m, y_m, yaw_rad + self.angles_rad)
        if noise_m > 0:
            distances = distances + rng.normal(0.0, noise_m, distances.shape)
        too_far, too_near = distances > self.range_max_m, distances < self.range_min_m
        if self.no_return == 0.0:
            distances = np.where(too_far | too_near, 0.0, distances)
        else:
            distances = np.where(too_far, np.inf, np.where(too_near, -np.inf, distances))
        return distances.astype(np.float32)
