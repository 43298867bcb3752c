"""Small scenario files for the world's tests: a valid base and a way to vary it."""
import copy

import yaml

from sim_node.scenario import load_scenario

BASE = {
    'name': 'test_arena',
    'arena': {'width_px': 800, 'height_px': 600},
    'obstacles': [],
    'target': {'center_px': [700, 300], 'size_px': [30, 30]},
    'start_circles': [{'center_px': [600, 450], 'radius_px': 20}],
}


def scenario_data(**fields):
    """BASE with top-level fields replaced."""
    data = copy.deepcopy(BASE)
    data.update(copy.deepcopy(fields))
    return data


def write_scenario(folder, data, name='scenario.yaml'):
    path = folder / name
    path.write_text(yaml.safe_dump(data))
    return path


def make_scenario(folder, **fields):
    """A loaded (so validated) scenario: BASE with fields replaced."""
    return load_scenario(str(write_scenario(folder, scenario_data(**fields))))
