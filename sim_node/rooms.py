"""Rooms without end: random arenas of the world's shapes, each with a way to the target.

`room_data(seed)` draws one room from its own numpy stream (SeedSequence(seed): room
seeds are not session seeds), so a seed always gives the same room. Like scenarios 1-4
(docs/world.md): an 800 x 600 px arena, one target box, two start circles of radius
40 px far from the target, and five obstacles (circles, boxes, rotated boxes, convex
polygons), one on the way from each start circle to the target, the rest anywhere.
Every gap, between obstacles and between an obstacle and a wall, the target or a start
circle, is at least GAP_PX wide, so there are no dead ends and no narrow slots; and the
planner must find a path from every start circle to the target for a disc of
PATH_RADIUS_PX (the robot inflated), or the room is drawn again from the same stream.
"""
import math
import sys
from pathlib import Path

import numpy as np
import pymunk
import yaml

from sim_node.arena import Arena
from sim_node.planner import unreachable_start_circles
from sim_node.shapes import Box, Circle, Polygon, StartCircle

PREFIX = 'generated'           # 'generated7': the room of seed 7 with the default options
WIDTH_PX, HEIGHT_PX = 800, 600
N_OBSTACLES = 5                # 6 with these gaps: 1 draw in 100 fits
N_START_CIRCLES = 2
START_RADIUS_PX = 40
TARGET_SIZE_PX = 30
GAP_PX = 80                    # the shipped scenarios' rule: gaps of 80 px or more
PATH_RADIUS_PX = 40.0          # the planner's disc: the robot (10 px) inflated to half a gap
START_TARGET_FRACTION = 0.4    # start circles at least this share of the diagonal from the target
START_SPACING_PX = 200         # between two start circles' centres
ON_THE_WAY_PX = 60             # an obstacle on the way lies this near the start-target line
TRIES_PER_OBSTACLE = 100
MAX_DRAWS = 1000               # the defaults take about 4; options that cannot fit stop here
KINDS = ('circle', 'box', 'rotated box', 'polygon')


def room_name(seed, width_px=WIDTH_PX, height_px=HEIGHT_PX, n_obstacles=N_OBSTACLES,
              n_start_circles=N_START_CIRCLES):
    """'generated7' for the default options, else the options too."""
    options = (width_px, height_px, n_obstacles, n_start_circles)
    if options == (WIDTH_PX, HEIGHT_PX, N_OBSTACLES, N_START_CIRCLES):
        return f'{PREFIX}{seed}'
    return f'{PREFIX}{seed}_{width_px}x{height_px}_{n_obstacles}obstacles_{n_start_circles}starts'


def room_data(seed, width_px=WIDTH_PX, height_px=HEIGHT_PX, n_obstacles=N_OBSTACLES,
              n_start_circles=N_START_CIRCLES):
    """The scenario mapping (as in a scenario YAML file, whole px and degrees) of room `seed`."""
    for name, value, low in (('seed', seed, 0), ('width_px', width_px, 4 * GAP_PX),
                             ('height_px', height_px, 4 * GAP_PX), ('n_obstacles', n_obstacles, 0),
                             ('n_start_circles', n_start_circles, 1)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f'{name} must be a whole number >= {low}, got {value!r}')
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    for _ in range(MAX_DRAWS):
        room = _draw(rng, width_px, height_px, n_obstacles, n_start_circles)
        if room is not None:
            break
    else:
        raise ValueError(f'no room of {n_obstacles} obstacles and {n_start_circles} start '
                         f'circle(s) fits a {width_px} x {height_px} px arena in {MAX_DRAWS} '
                         'draws; ask for fewer, or a larger arena')
    obstacles, target, circles = room
    return {
        'name': room_name(seed, width_px, height_px, n_obstacles, n_start_circles),
        'description': f'Generated room, seed {seed}: {n_obstacles} obstacles, '
                       f'{n_start_circles} start circle(s) (snn-nav scenario generate).',
        'arena': {'width_px': width_px, 'height_px': height_px},
        'obstacles': [_obstacle_data(obstacle) for obstacle in obstacles],
        'target': {'center_px': list(target.center_px), 'size_px': list(target.size_px)},
        'start_circles': [{'center_px': [c.x_px, c.y_px], 'radius_px': c.radius_px}
                          for c in circles],
    }


def room_yaml(seed, **options):
    """room_data as the text of a scenario file."""
    return yaml.safe_dump(room_data(seed, **options), sort_keys=False, default_flow_style=None,
                          width=100)


def _draw(rng, width_px, height_px, n_obstacles, n_start_circles):
    """(obstacles, target, start circles) of one try, or None when it fails."""
    margin_px = START_RADIUS_PX + GAP_PX
    diagonal_px = math.hypot(width_px, height_px)
    half = TARGET_SIZE_PX // 2
    target = Box((_whole(rng, half + GAP_PX, width_px - half - GAP_PX),
                  _whole(rng, half + GAP_PX, height_px - half - GAP_PX)),
                 (TARGET_SIZE_PX, TARGET_SIZE_PX))
    circles = []
    for _ in range(n_start_circles):
        for _ in range(TRIES_PER_OBSTACLE):
            x_px = _whole(rng, margin_px, width_px - margin_px)
            y_px = _whole(rng, margin_px, height_px - margin_px)
            if (math.dist((x_px, y_px), target.center_px) >= START_TARGET_FRACTION * diagonal_px
                    and all(math.dist((x_px, y_px), c[:2]) >= START_SPACING_PX for c in circles)):
                circles.append(StartCircle(x_px, y_px, START_RADIUS_PX))
                break
        else:
            return None
    space = Arena(width_px, height_px, (), target).space
    obstacles = []
    for index in range(n_obstacles):
        kind = KINDS[int(rng.integers(len(KINDS)))]
        for _ in range(TRIES_PER_OBSTACLE):
            if index < len(circles):          # one on the way from each start circle
                start = circles[index]
                share = rng.uniform(0.3, 0.7)
                centre = tuple(int(round(share * t + (1.0 - share) * s
                                         + rng.uniform(-ON_THE_WAY_PX, ON_THE_WAY_PX)))
                               for t, s in zip(target.center_px, start[:2]))
            else:
                centre = (_whole(rng, 0, width_px), _whole(rng, 0, height_px))
            obstacle = _shape(rng, kind, centre)
            if _keeps_gaps(space, obstacle, circles):
                obstacles.append(obstacle)
                space.add(obstacle.make_shape(space.static_body))
                break
        else:
            return None
    arena = Arena(width_px, height_px, obstacles, target)
    if unreachable_start_circles(arena, circles, PATH_RADIUS_PX):
        return None
    return obstacles, target, circles


def _whole(rng, low, high):
    return int(rng.integers(low, high + 1))


def _shape(rng, kind, centre):
    """One obstacle of a kind (KINDS) around centre: whole px and degrees."""
    if kind == 'circle':
        return Circle(centre, _whole(rng, 25, 45))
    if kind in ('box', 'rotated box'):
        size = [_whole(rng, 25, 35), _whole(rng, 80, 160)]
        if rng.random() < 0.5:
            size.reverse()
        return Box(centre, tuple(size), _whole(rng, 1, 179) if kind == 'rotated box' else 0)
    n_vertices = _whole(rng, 3, 6)
    # Vertices on a circle (so convex), each within a quarter step of its regular place
    # (so at least half a step apart: no two merge or fall in line once rounded).
    step_rad = 2.0 * math.pi / n_vertices
    angles = rng.uniform(0.0, step_rad) + step_rad * (
        np.arange(n_vertices) + rng.uniform(-0.25, 0.25, n_vertices))
    radius_px = _whole(rng, 35, 60)
    return Polygon(tuple((int(round(centre[0] + radius_px * math.cos(a))),
                          int(round(centre[1] + radius_px * math.sin(a)))) for a in angles))


def _keeps_gaps(space, obstacle, circles):
    """Whether obstacle stays GAP_PX from the walls, obstacles and target in space, and
    START_RADIUS_PX + GAP_PX from every start circle's centre."""
    body = pymunk.Body(body_type=pymunk.Body.STATIC)
    shape = obstacle.make_shape(body)
    shape.cache_bb()            # a shape outside any space: place it before point queries
    if isinstance(shape, pymunk.Circle):
        grown = pymunk.Circle(body, shape.radius + GAP_PX, shape.offset)
    else:
        grown = pymunk.Poly(body, shape.get_vertices(), radius=GAP_PX)
    if space.shape_query(grown):
        return False
    return all(shape.point_query(c[:2]).distance >= START_RADIUS_PX + GAP_PX for c in circles)


def _obstacle_data(obstacle):
    if isinstance(obstacle, Circle):
        return {'type': 'circle', 'center_px': list(obstacle.center_px),
                'radius_px': obstacle.radius_px}
    if isinstance(obstacle, Box):
        data = {'type': 'box', 'center_px': list(obstacle.center_px),
                'size_px': list(obstacle.size_px)}
        if obstacle.angle_deg:
            data['angle_deg'] = obstacle.angle_deg
        return data
    return {'type': 'polygon', 'vertices_px': [list(v) for v in obstacle.vertices_px]}


def cli_generate(args):
    """`snn-nav scenario generate --seed K --out FILE.yaml [--width-px ...]`."""
    try:
        text = room_yaml(args.seed, width_px=args.width_px, height_px=args.height_px,
                         n_obstacles=args.obstacles, n_start_circles=args.start_circles)
    except ValueError as error:
        print(f'snn-nav scenario generate: {error}', file=sys.stderr)
        return 2
    try:
        Path(args.out).write_text(text)
    except OSError as error:
        print(f'snn-nav scenario generate: --out {args.out}: {error}', file=sys.stderr)
        return 2
    print(f'wrote {args.out}')
    return 0
