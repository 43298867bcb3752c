"""The world's shapes (model.md section 9): what a scenario's obstacles, target and start
circles are, each able to make its pymunk shape.

They sit below both the scenario files (sim_node.scenario) and the room generator
(sim_node.rooms), which build rooms of the same shapes.
"""
from dataclasses import dataclass
from typing import NamedTuple

import pymunk


@dataclass(frozen=True)
class Box:
    """A rectangle of size_px = (width, height), turned angle_deg counter-clockwise."""
    center_px: tuple
    size_px: tuple
    angle_deg: float = 0.0

    @property
    def vertices_px(self):
        half_w, half_h = self.size_px[0] / 2.0, self.size_px[1] / 2.0
        corners = ((-half_w, -half_h), (half_w, -half_h), (half_w, half_h), (-half_w, half_h))
        return tuple(tuple(pymunk.Vec2d(*corner).rotated_degrees(self.angle_deg)
                           + self.center_px) for corner in corners)

    def make_shape(self, body):
        return pymunk.Poly(body, self.vertices_px)


@dataclass(frozen=True)
class Circle:
    center_px: tuple
    radius_px: float

    def make_shape(self, body):
        return pymunk.Circle(body, self.radius_px, offset=self.center_px)


@dataclass(frozen=True)
class Polygon:
    """A convex polygon (pymunk's Poly is convex; build other shapes from several)."""
    vertices_px: tuple

    def make_shape(self, body):
        return pymunk.Poly(body, self.vertices_px)


class StartCircle(NamedTuple):
    x_px: float
    y_px: float
    radius_px: float
