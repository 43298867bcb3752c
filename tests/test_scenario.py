"""Scenario files: the shipped three load and are solvable; every bad field is named."""
import json
from importlib import resources

import pytest

from sim_node.scenario import (Box, Circle, Polygon, ScenarioError, load_scenario,
                               shipped_scenarios, unreachable_start_circles)
from snn_nav.cli import main as snn_nav
from scenario_files import make_scenario, scenario_data, write_scenario

SHIPPED_FILE = resources.files('sim_node') / 'scenarios' / 'scenario1.yaml'


def test_the_papers_three_scenarios_and_a_fourth_are_shipped():
    assert shipped_scenarios() == ['scenario1', 'scenario2', 'scenario3', 'scenario4']


@pytest.mark.parametrize('spec', ['1', 'scenario1', str(SHIPPED_FILE)])
def test_number_name_and_path_give_the_same_scenario(spec):
    scenario = load_scenario(spec)
    reference = load_scenario('1')
    assert scenario.name == 'scenario1'
    assert (scenario.obstacles, scenario.target, scenario.start_circles) == \
        (reference.obstacles, reference.target, reference.start_circles)
    assert scenario.number == (None if spec.endswith('.yaml') else 1)


@pytest.mark.parametrize('spec,schedule,snn,circles', [
    ('1', 'random', (20, 30), 2), ('2', 'alternate', (20, 20), 2), ('3', 'random', (20, 20), 1),
    ('4', 'random', (20, 20), 2)])
def test_shipped_scenarios_follow_spec_9(spec, schedule, snn, circles):
    scenario = load_scenario(spec)
    assert (scenario.width_px, scenario.height_px) == (800.0, 600.0)
    assert scenario.learning_schedule == schedule
    assert scenario.trial_counts('snn') == snn
    assert scenario.trial_counts('qlearning') == (2000, 100)
    assert len(scenario.start_circles) == circles
    assert scenario.target.size_px == (30.0, 30.0)
    assert scenario.robot_radius_px == 10.0


def test_the_layouts_of_spec_9():
    """Target central in 1; shapes of every kind in 2; one bottom-right start circle in 3."""
    assert {type(o) for o in load_scenario('2').obstacles} == {Box, Circle, Polygon}
    assert load_scenario('1').target.center_px == (400.0, 300.0)
    (circle,) = load_scenario('3').start_circles
    assert circle.x_px > 600 and circle.y_px < 150


@pytest.mark.parametrize('spec', ['1', '2', '3', '4'])
def test_shipped_scenarios_are_solvable_even_for_a_robot_four_times_wider(spec):
    """Gaps of >= 80 px: a disc of radius 40 px still finds a path (learnable scenarios)."""
    scenario = load_scenario(spec)
    assert unreachable_start_circles(scenario.arena(), scenario.start_circles, 10.0) == []
    assert unreachable_start_circles(scenario.arena(), scenario.start_circles, 40.0) == []


def _wall_with_gap(gap_px):
    """A wall across the arena at x = 400 with one gap centred at y = 300."""
    length = 300 - gap_px / 2.0
    return [{'type': 'box', 'center_px': [400, length / 2], 'size_px': [20, length]},
            {'type': 'box', 'center_px': [400, 600 - length / 2], 'size_px': [20, length]}]


def test_a_gap_wide_enough_for_the_robot_is_passable(tmp_path):
    scenario = make_scenario(tmp_path, obstacles=_wall_with_gap(60),
                             start_circles=[{'center_px': [100, 300], 'radius_px': 20}])
    assert len(scenario.obstacles) == 2


def test_a_gap_narrower_than_the_robot_is_rejected(tmp_path):
    with pytest.raises(ScenarioError) as error:
        make_scenario(tmp_path, obstacles=_wall_with_gap(18),
                      start_circles=[{'center_px': [100, 300], 'radius_px': 20},
                                     {'center_px': [600, 450], 'radius_px': 20}])
    assert error.value.field == 'start_circles[0]'
    assert 'no collision-free path' in str(error.value)


def _obstacle(**fields):
    return {'obstacles': [fields]}


BROKEN = [
    # (changes to the valid base, field named, words of the problem)
    ({'arena': None}, 'arena', 'must be a mapping'),
    ({'arena': {'width_px': -800, 'height_px': 600}}, 'arena.width_px', 'must be positive'),
    ({'arena': {'width_px': 'wide', 'height_px': 600}}, 'arena.width_px', 'finite number'),
    ({'arena': {'width_px': True, 'height_px': 600}}, 'arena.width_px', 'finite number'),
    ({'arena': {'width': 800, 'height_px': 600}}, 'arena.width', 'unknown field'),
    ({'arena': {'width_px': 800}}, 'arena.height_px', 'is required'),
    ({'obstacles': {'type': 'box'}}, 'obstacles', 'must be a list'),
    (_obstacle(type='circle', center_px=[300, 300], radius_px=-5), 'obstacles[0].radius_px',
     'must be positive'),
    (_obstacle(type='triangle', center_px=[300, 300]), 'obstacles[0].type',
     'must be one of box, circle, polygon'),
    (_obstacle(type='circle', center_px=[300, 300], radius=5), 'obstacles[0].radius',
     'unknown field'),
    (_obstacle(type='circle', center_px=[300, 300], radius_px=5, size_px=[1, 1]),
     'obstacles[0].size_px', 'unknown field'),
    (_obstacle(type='box', center_px=[300, 300]), 'obstacles[0].size_px', 'is required'),
    (_obstacle(type='box', center_px=[300], size_px=[10, 10]), 'obstacles[0].center_px',
     'must be a pair'),
    (_obstacle(type='box', center_px=[300, 300], size_px=[0, 10]), 'obstacles[0].size_px[0]',
     'must be positive'),
    (_obstacle(type='box', center_px=[300, 300], size_px=[10, 10], angle_deg='steep'),
     'obstacles[0].angle_deg', 'finite number'),
    (_obstacle(type='polygon', vertices_px=[[100, 100], [200, 100], [150, 120], [200, 200],
                                            [100, 200]]),
     'obstacles[0].vertices_px', 'convex'),
    (_obstacle(type='polygon', vertices_px=[[100, 100], [200, 100]]), 'obstacles[0].vertices_px',
     'at least 3'),
    (_obstacle(type='circle', center_px=[790, 100], radius_px=20), 'obstacles[0]',
     'outside the 800 x 600 px arena'),
    (_obstacle(type='circle', center_px=[700, 300], radius_px=30), 'target',
     'overlaps or touches obstacles[0]'),
    ({'target': {'center_px': [795, 300], 'size_px': [30, 30]}}, 'target', 'outside'),
    ({'target': {'center_px': [700, 300]}}, 'target.size_px', 'is required'),
    (_obstacle(type='circle', center_px=[640, 450], radius_px=15), 'start_circles[0]',
     'could overlap obstacles[0]'),
    ({'start_circles': [{'center_px': [600, 585], 'radius_px': 20}]}, 'start_circles[0]',
     'could overlap the arena wall (top)'),
    ({'start_circles': [{'center_px': [660, 300], 'radius_px': 20}]}, 'target',
     'overlaps start_circles[0]'),
    ({'start_circles': []}, 'start_circles', 'at least 1'),
    ({'start_circles': [{'center_px': [600, 450], 'radius_px': 0}]},
     'start_circles[0].radius_px', 'must be positive'),
    ({'learning_schedule': 'cyclic'}, 'learning_schedule', 'must be one of random, alternate'),
    ({'trials': {'snn': {'learning': -1, 'testing': 20},
                 'qlearning': {'learning': 2000, 'testing': 100}}},
     'trials.snn.learning', 'whole number'),
    ({'trials': {'snn': {'learning': 20, 'testing': 20}}}, 'trials.qlearning', 'is required'),
    ({'robot_radius_px': 0}, 'robot_radius_px', 'must be positive'),
    ({'obstacle': []}, 'obstacle', 'unknown field'),
    ({'name': 5}, 'name', 'non-empty string'),
    (_obstacle(type='box', center_px=[650, 300], size_px=[20, 600]), 'start_circles[0]',
     'no collision-free path'),
]


@pytest.mark.parametrize('changes,field,problem', BROKEN)
def test_every_bad_field_is_named_with_its_problem(tmp_path, changes, field, problem):
    path = write_scenario(tmp_path, scenario_data(**changes))
    with pytest.raises(ScenarioError) as error:
        load_scenario(str(path))
    assert error.value.field == field
    assert problem in error.value.problem
    assert str(error.value).startswith(f'{path}: {field}: ')


@pytest.mark.parametrize('text,problem', [
    ('', 'is empty'), ('obstacles: [unclosed', 'not valid YAML'),
    ('- 1\n- 2\n', 'must be a mapping')])
def test_a_file_that_is_no_scenario_is_named(tmp_path, text, problem):
    path = tmp_path / 'broken.yaml'
    path.write_text(text)
    with pytest.raises(ScenarioError, match=problem) as error:
        load_scenario(str(path))
    assert error.value.field == '(file)'


@pytest.mark.parametrize('spec,problem', [('7', 'no shipped scenario'),
                                          ('no/such/file.yaml', 'no such file')])
def test_unknown_names_and_missing_files_are_named(spec, problem):
    with pytest.raises(ScenarioError, match=problem):
        load_scenario(spec)


def test_scenario_show_draws_the_map_and_a_run(tmp_path, capsys):
    run = tmp_path / 'result.json'
    run.write_text(json.dumps({'trials': [
        {'phase': 'learning', 'outcome': 'collision', 'steps': 3, 'steering_moves': 1,
         'path': [[90, 300], [105, 300], [120, 310]]},
        {'phase': 'testing', 'outcome': 'arrival', 'steps': 2, 'steering_moves': 0,
         'path': [[100, 290], [115, 290]]}]}))
    out = tmp_path / 'map.png'
    assert snn_nav(['scenario', 'show', '1', '--out', str(out), '--run', str(run)]) == 0
    assert out.read_bytes().startswith(b'\x89PNG')


@pytest.mark.parametrize('argv,problem', [
    (['scenario', 'show', 'scenario9'], 'no shipped scenario'),
    (['scenario', 'show', '1', '--run', 'missing.json'], '--run missing.json')])
def test_scenario_show_reports_bad_input(tmp_path, capsys, argv, problem):
    assert snn_nav(argv + ['--out', str(tmp_path / 'map.png')]) == 2
    assert problem in capsys.readouterr().err
    assert not (tmp_path / 'map.png').exists()


def test_trial_counts_name_an_unknown_family():
    with pytest.raises(ValueError, match="'S4'"):
        load_scenario('1').trial_counts('S4')
