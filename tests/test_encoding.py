"""Readings -> group rates (model.md sections 2 and 10.1): the paper's tables and codes,
and the extended ones."""
import math
from dataclasses import replace

import numpy as np
import pytest

from sim_node.observation import Observation
from snn_nav.snn.config import NetworkConfig
from snn_nav.snn.encoding import group_frequencies_hz, input_groups
from snn_nav.snn.rewards import obstacle_side

PAPER = NetworkConfig()
EXTENDED = NetworkConfig(ultrasonic_code='proximity', target_code='bearing_pair')


def obs(ranges_px, distance_px, bearing_deg):
    return Observation(np.array(ranges_px) / 100.0, distance_px / 100.0,
                       math.radians(bearing_deg))


def test_the_paper_encoding_is_table_v_b():
    # Beams 50, 150, 250, 300, 99 px -> 0, 50, 100, 100, 0 Hz; distance 450 px -> the
    # third quarter (75 Hz); bearing -90 deg -> region 2 (right) -> 50 Hz.
    rates = group_frequencies_hz(obs([50, 150, 250, 300, 99], 450, -90), PAPER)
    assert rates.tolist() == [0.0, 50.0, 100.0, 100.0, 0.0, 75.0, 50.0]
    assert input_groups(PAPER)[-1] == 'target_angle' and len(input_groups(PAPER)) == 7
    reference = NetworkConfig(hidden='reference', frequency_table='reference')
    assert group_frequencies_hz(obs([50, 150, 250, 300, 99], 450, -90),
                                reference).tolist() == [0, 20, 40, 40, 0, 30, 20]


def test_proximity_fires_the_near_beams_with_the_same_frequencies():
    rates = group_frequencies_hz(obs([50, 150, 250, 300, 99], 450, -90), EXTENDED)
    assert rates[:5].tolist() == [100.0, 50.0, 0.0, 0.0, 100.0]


@pytest.mark.parametrize('bearing_deg, right_hz, left_hz', [
    (0.0, 0.0, 0.0), (-45.0, 50.0, 0.0), (-90.0, 100.0, 0.0), (30.0, 0.0, 100 / 3),
    (135.0, 0.0, 100.0), (-170.0, 100.0, 0.0)])
def test_the_bearing_pair_fires_the_target_side_in_proportion_to_the_bearing(
        bearing_deg, right_hz, left_hz):
    assert input_groups(EXTENDED)[-3:] == ('target_distance', 'target_right', 'target_left')
    rates = group_frequencies_hz(obs([300] * 5, 450, bearing_deg), EXTENDED)
    assert len(rates) == 8 and rates[5] == 75.0
    assert rates[6:] == pytest.approx([right_hz, left_hz], abs=1e-4)


SIDED = NetworkConfig(ultrasonic_code='proximity', target_code='bearing_pair',
                      front_code='sided')


@pytest.mark.parametrize('ranges_px, right_hz, left_hz', [
    ([300, 300, 50, 300, 300], 100.0, 0.0),   # only the front is near: a tie, the right
    ([300, 150, 50, 300, 300], 100.0, 0.0),   # the right diagonal nearer
    ([300, 300, 150, 250, 80], 0.0, 50.0),    # the left beam nearest: the left
    ([150, 300, 50, 180, 300], 0.0, 100.0),   # sides tie (100-199 px), left diagonal nearer
    ([300, 300, 250, 120, 300], 0.0, 0.0)])   # the front clear: both silent
def test_the_sided_front_fires_the_group_of_the_side_the_rewards_name(
        ranges_px, right_hz, left_hz):
    names = input_groups(SIDED)
    assert names[:6] == ('us_right', 'us_right_diag', 'us_front_right', 'us_front_left',
                         'us_left_diag', 'us_left') and len(names) == 9
    rates = group_frequencies_hz(obs(ranges_px, 450, 0.0), SIDED)
    assert rates[2:4].tolist() == [right_hz, left_hz]
    one = group_frequencies_hz(obs(ranges_px, 450, 0.0), EXTENDED)
    assert rates[[0, 1, 4, 5]].tolist() == one[[0, 1, 3, 4]].tolist()
    side = obstacle_side(np.array(ranges_px, dtype=float), 'nearest_interval')
    if right_hz or left_hz:
        assert (side == 'right') == (right_hz > 0)


@pytest.mark.parametrize('code', ['region_rate', 'bearing_pair'])
def test_the_target_side_falls_silent_while_an_obstacle_is_within_the_nearest_interval(code):
    gated = NetworkConfig(ultrasonic_code='proximity', target_code=code,
                          target_near_obstacle='silent')
    firing = NetworkConfig(ultrasonic_code='proximity', target_code=code)
    n_side = 1 if code == 'region_rate' else 2
    for ranges_px, near in (([300, 300, 300, 99, 300], True), ([300, 300, 300, 100, 300], False),
                            ([300] * 5, False)):
        rates = group_frequencies_hz(obs(ranges_px, 450, 60.0), gated)
        free = group_frequencies_hz(obs(ranges_px, 450, 60.0), firing)
        assert rates[:-n_side].tolist() == free[:-n_side].tolist()   # beams, distance
        assert free[-n_side:].max() > 0
        assert rates[-n_side:].tolist() == ([0.0] * n_side if near else free[-n_side:].tolist())


GRADED = NetworkConfig(ultrasonic_code='graded', target_code='bearing_pair', front_code='sided')


def test_the_graded_code_fires_by_how_near_and_meets_proximity_at_the_interval_edges():
    graded = NetworkConfig(ultrasonic_code='graded', target_code='bearing_pair')
    rates = group_frequencies_hz(obs([0, 50, 150, 199, 250], 450, 0.0), graded)
    assert rates[:5] == pytest.approx([100.0, 75.0, 25.0, 0.5, 0.0])
    for edges_px in ([0, 100, 200, 300, 100], [100, 200, 0, 200, 300]):
        assert group_frequencies_hz(obs(edges_px, 450, 0.0), graded)[:5].tolist() == \
            group_frequencies_hz(obs(edges_px, 450, 0.0), EXTENDED)[:5].tolist()


def test_under_the_graded_code_the_sided_front_follows_the_nearest_reading():
    # Each side's nearest beam in the middle interval: the intervals tie and their rule
    # picks the left (its diagonal in the nearer interval); the right beam reads nearest
    # (105 px), so the right fires.
    ranges_px = [105, 250, 120, 180, 300]
    rates = group_frequencies_hz(obs(ranges_px, 450, 0.0), GRADED)
    assert rates[2] == pytest.approx(40.0) and rates[3] == 0.0
    assert obstacle_side(np.array(ranges_px, dtype=float), 'nearest_reading') == 'right'
    assert obstacle_side(np.array(ranges_px, dtype=float), 'nearest_interval') == 'left'


@pytest.mark.parametrize('nearest_px, share', [(300, 1.0), (100, 1.0), (60, 0.6), (0, 0.0)])
def test_the_target_side_fades_with_the_nearest_reading(nearest_px, share):
    fading = NetworkConfig(ultrasonic_code='graded', target_code='bearing_pair',
                           target_near_obstacle='fade')
    ranges_px = [300, 300, 300, nearest_px, 300]
    rates = group_frequencies_hz(obs(ranges_px, 450, 45.0), fading)
    free = group_frequencies_hz(obs(ranges_px, 450, 45.0), replace(fading,
                                                                   target_near_obstacle='fire'))
    assert rates[:-2].tolist() == free[:-2].tolist() and free[-1] == pytest.approx(50.0)
    assert rates[-2:] == pytest.approx(free[-2:] * share)


@pytest.mark.parametrize('nearest_px, target_px, share', [
    (60, 450, 0.6), (60, 80, 0.75), (60, 60, 1.0), (80, 40, 1.0), (20, 40, 0.5), (0, 40, 0.0)])
def test_beyond_the_target_an_obstacle_does_not_fade_it(nearest_px, target_px, share):
    # the fade's 100 px edge comes down to the target's distance: a wall behind a target
    # in a corner leaves its pull whole, one between them still weakens it
    beyond = NetworkConfig(ultrasonic_code='graded', target_code='bearing_pair',
                           target_near_obstacle='fade_beyond_target')
    ranges_px = [300, 300, 300, nearest_px, 300]
    rates = group_frequencies_hz(obs(ranges_px, target_px, 45.0), beyond)
    free = group_frequencies_hz(obs(ranges_px, target_px, 45.0),
                                replace(beyond, target_near_obstacle='fire'))
    faded = group_frequencies_hz(obs(ranges_px, target_px, 45.0),
                                 replace(beyond, target_near_obstacle='fade'))
    assert rates[:-2].tolist() == free[:-2].tolist() and free[-1] == pytest.approx(50.0)
    assert rates[-2:] == pytest.approx(free[-2:] * share)
    if target_px >= 100:                    # the target beyond the edge: fade's own share
        assert rates.tolist() == faded.tolist()
