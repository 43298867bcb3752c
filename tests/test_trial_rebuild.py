"""Trials rebuilt from /odom + /trial/outcome, and what counts as a steering movement."""
from snn_nav.bags.trial_rebuild import TrialRebuilder
from snn_nav.experiments.methods import method_config
from snn_nav.experiments.session import movement_threshold_deg
from snn_nav.wire import messages as m

PERIOD_S = 0.5


def step(trial, k, theta_deg, outcome='running'):
    """(odom, TrialEvent) of step k: 15 px along +x per step, reached by steering theta;
    the odometry as it comes off the wire."""
    odom = m.odom_cdr((100.0 + 15.0 * k, 300.0, 0.0), theta_deg, 0.15, PERIOD_S,
                      k * m.period_ns(PERIOD_S))
    return m.odometry_from_cdr(odom), m.TrialEvent(trial, k, outcome)


def test_a_trial_is_its_steps_from_step_0_to_its_outcome():
    rebuilder = TrialRebuilder(PERIOD_S, movement_threshold_deg=2.0)
    steps = [step(1, 0, 0.0), step(1, 1, 2.0), step(1, 2, -2.5), step(1, 3, 30.0, 'arrival')]
    records = [rebuilder.add(*s) for s in steps]
    assert records[:3] == [None] * 3 and rebuilder.trial is None
    assert records[3] == {'outcome': 'arrival', 'steps': 3, 'steering_moves': 2,
                          'path': [[100.0, 300.0], [115.0, 300.0], [130.0, 300.0],
                                   [145.0, 300.0]]}


def test_a_trial_whose_start_was_missed_yields_nothing():
    rebuilder = TrialRebuilder(PERIOD_S, movement_threshold_deg=1.0)
    assert rebuilder.add(*step(1, 0, 0.0)) is None and rebuilder.trial == 1
    assert rebuilder.add(*step(2, 4, 5.0, 'collision')) is None     # trial 2 began unseen
    assert rebuilder.add(*step(3, 0, 0.0)) is None and rebuilder.trial == 3
    assert rebuilder.add(*step(3, 1, 5.0, 'timeout'))['steering_moves'] == 1


def test_the_movement_threshold_is_the_method_configs():
    assert movement_threshold_deg(method_config('Q')) == 1.0
    assert movement_threshold_deg(method_config('S4')) == 1.0
    assert movement_threshold_deg(method_config(
        'S2', {'steering.movement_threshold_deg': 4.5})) == 4.5
