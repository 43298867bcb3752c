"""Goals in the robot's odom frame: parsing, the route visited in turn, and the target reading.

A goal is a point (x_m, y_m) in frame `odom` (REP 105). There is no tf2 here, so a goal
given in any other frame cannot be placed and is refused (`accepts_frame`). The route is
a list visited in turn: an arrival makes the next goal the target, and after the last
one the first again, so a robot patrols while it learns. The target reading is what the
simulator's target sensors give (model.md section 2.1): the distance from the robot's
centre to the goal, clipped at the sensor's 8 m, and the goal's bearing from the
heading, counter-clockwise positive, in (-pi, pi].
"""
import math

from sim_node.observation import PX_PER_M, TARGET_RANGE_PX

GOAL_FRAMES = ('odom', '')          # '' : the robot's own odom frame, as RViz may leave it
TARGET_RANGE_M = TARGET_RANGE_PX / PX_PER_M


def parse_goals(text):
    """[(x_m, y_m)] of a text such as '1.5,0 1.5,1.5' (points apart by spaces, x and y
    by a comma); a ValueError names the item that is not a finite point."""
    goals = []
    for item in text.split():
        try:
            x_m, y_m = (float(value) for value in item.split(','))
        except ValueError:
            raise ValueError(f'goal {item!r} is not "x,y" (metres in frame odom)') from None
        if not (math.isfinite(x_m) and math.isfinite(y_m)):
            raise ValueError(f'goal {item!r} is not a finite point')
        goals.append((x_m, y_m))
    return goals


def accepts_frame(frame_id):
    """Whether a goal stamped in `frame_id` can be used as it is (the odom frame)."""
    return frame_id in GOAL_FRAMES


def wrap_rad(angle_rad):
    """An angle in (-pi, pi]."""
    wrapped = math.remainder(angle_rad, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped


def target_reading(pose, goal):
    """(distance_m clipped at 8 m, bearing_rad) of `goal` from pose (x_m, y_m, yaw_rad)."""
    x_m, y_m, yaw_rad = pose
    dx_m, dy_m = goal[0] - x_m, goal[1] - y_m
    return (min(math.hypot(dx_m, dy_m), TARGET_RANGE_M),
            wrap_rad(math.atan2(dy_m, dx_m) - yaw_rad))


def distance_m(pose, goal):
    """Centre-to-goal distance, unclipped (what arrival is judged by)."""
    return math.hypot(goal[0] - pose[0], goal[1] - pose[1])


class GoalRoute:
    """The goals visited in turn; `target` is the current one (None: no goal yet)."""

    def __init__(self, goals=()):
        self.goals = list(goals)
        self.index = 0

    @property
    def target(self):
        return self.goals[self.index] if self.goals else None

    def advance(self):
        """After an arrival: the next goal (the first after the last)."""
        if self.goals:
            self.index = (self.index + 1) % len(self.goals)

    def replace(self, goal):
        """A goal sent on /goal_pose: the only goal from now on (Nav2's convention)."""
        self.goals, self.index = [goal], 0
