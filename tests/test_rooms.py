"""Generated rooms: every one has a planned, collision-free path to the target, a seed
always gives the same room, and a room works wherever a scenario does."""
import json

import pytest

from sim_node.arena import RAY_FILTER, Arena
from sim_node.planner import Plan, unreachable_start_circles
from sim_node.rooms import PATH_RADIUS_PX, room_data, room_yaml
from sim_node.scenario import load_scenario
from sim_node.shapes import Box, StartCircle
from snn_nav.cli import main as snn_nav

SEEDS = range(20)          # the rooms the results report on


@pytest.fixture(scope='module')
def rooms():
    return {seed: load_scenario(f'generated{seed}') for seed in SEEDS}


def _collision_free(arena, path_px, radius_px):
    """Whether a disc of radius_px follows path_px without touching a wall or obstacle."""
    return all(arena.space.segment_query_first(a, b, radius_px, RAY_FILTER) is None
               for a, b in zip(path_px, path_px[1:]))


def test_every_room_has_a_path_from_each_start_circle_for_the_inflated_robot(rooms):
    for seed, scenario in rooms.items():
        arena = scenario.arena()
        assert unreachable_start_circles(arena, scenario.start_circles, PATH_RADIUS_PX) == []
        plan = Plan(arena, scenario.robot_radius_px)
        for circle in scenario.start_circles:
            path = [(circle.x_px, circle.y_px)] + plan.path_px((circle.x_px, circle.y_px))
            assert _collision_free(arena, path, scenario.robot_radius_px), seed
            assert arena.target_shape.point_query(path[-1]).distance <= \
                scenario.robot_radius_px, seed
            assert len(path) > 10       # the start circles are far from the target


def test_the_planner_says_no_path_in_a_blocked_room():
    wall = Box((400, 300), (20, 600))          # wall to wall across the arena
    arena = Arena(800, 600, [wall], Box((700, 300), (30, 30)))
    circles = [StartCircle(100, 300, 20)]
    assert unreachable_start_circles(arena, circles, 10.0) == [0]
    assert Plan(arena, 10.0).path_px((100, 300)) is None
    # A gap the robot fits through opens the way, and the path goes through the gap.
    halves = [Box((400, 130), (20, 260)), Box((400, 470), (20, 260))]
    arena = Arena(800, 600, halves, Box((700, 300), (30, 30)))
    path = Plan(arena, 10.0).path_px((100, 300))
    assert path is not None and _collision_free(arena, path, 10.0)
    assert any(abs(x - 400) < 5 and 260 < y < 340 for x, y in path)


def test_rooms_are_the_worlds_shapes_far_enough_from_each_start(rooms):
    kinds = set()
    for scenario in rooms.values():
        assert (scenario.width_px, scenario.height_px) == (800.0, 600.0)
        assert len(scenario.obstacles) == 5 and len(scenario.start_circles) == 2
        for obstacle in scenario.obstacles:
            kinds.add(type(obstacle).__name__ + (' rotated' if getattr(obstacle, 'angle_deg', 0)
                                                 else ''))
    assert kinds == {'Circle', 'Box', 'Box rotated', 'Polygon'}


def test_a_seed_always_gives_the_same_room_and_seeds_differ(tmp_path, rooms):
    out = tmp_path / 'room.yaml'
    assert snn_nav(['scenario', 'generate', '--seed', '7', '--out', str(out)]) == 0
    assert out.read_text() == room_yaml(7) == load_scenario('generated7').text
    from_file = load_scenario(str(out))
    assert (from_file.obstacles, from_file.target, from_file.start_circles) == \
        (rooms[7].obstacles, rooms[7].target, rooms[7].start_circles)
    assert len({scenario.text for scenario in rooms.values()}) == len(SEEDS)


def test_options_change_the_room_and_bad_ones_are_named(tmp_path, capsys):
    data = room_data(3, width_px=1000, height_px=700, n_obstacles=3, n_start_circles=1)
    assert data['arena'] == {'width_px': 1000, 'height_px': 700}
    assert (len(data['obstacles']), len(data['start_circles'])) == (3, 1)
    assert data['name'] != 'generated3'
    out = tmp_path / 'room.yaml'
    assert snn_nav(['scenario', 'generate', '--seed', '3', '--obstacles', '-1',
                    '--out', str(out)]) == 2
    assert 'n_obstacles must be a whole number >= 0, got -1' in capsys.readouterr().err
    assert not out.exists()
    assert snn_nav(['scenario', 'generate', '--seed', '3', '--width-px', '320',
                    '--height-px', '320', '--out', str(out)]) == 2
    assert 'no room of 5 obstacles and 2 start circle(s) fits a 320 x 320 px arena' in \
        capsys.readouterr().err


def test_a_generated_room_is_drawn_and_runs(tmp_path):
    assert snn_nav(['scenario', 'show', 'generated3', '--out', str(tmp_path / 'g.png')]) == 0
    assert (tmp_path / 'g.png').stat().st_size > 0
    out = tmp_path / 'run'
    assert snn_nav(['run', '--method', 'S4', '--scenario', 'generated3', '--seed', '0',
                    '--learn', '2', '--test', '1', '--no-figures', '--out', str(out)]) == 0
    result = json.loads((out / 'result.json').read_text())
    assert result['scenario'] == 'generated3'
    assert [trial['phase'] for trial in result['trials']] == ['learning'] * 2 + ['testing']
    assert load_scenario(result['scenario']).text == room_yaml(3)
