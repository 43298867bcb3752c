"""Readings -> group rates (model.md sections 2 and 10.1): the paper's tables and codes,
and the extended ones."""
import math

import numpy as np
import pytest

from sim_node.observation import Observation
from snn_nav.snn.config import NetworkConfig
from snn_nav.snn.encoding import group_frequencies_hz, input_groups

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
