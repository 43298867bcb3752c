"""`snn-nav analyze`: the trials, SR and N_mv of a bag equal what the run reported."""
import json
import subprocess
import sys
from importlib import resources
from pathlib import Path

from recorded_run import EXPECTED_TRIALS, write_run_bag
from snn_nav.bags.analysis import analyze
from snn_nav.bags.writer import BagWriter
from snn_nav.cli import main as snn_nav
from snn_nav.wire import messages as m

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / 'bags' / 'sample.mcap'
RESULT_KEYS = ('sr_learning', 'sr_testing', 'nmv_learning', 'nmv_testing', 'trials')
PNG_MAGIC = b'\x89PNG'


def test_a_hand_made_run_gives_its_hand_counted_trials_and_figures(tmp_path, capsys):
    bag = tmp_path / 'run.mcap'
    write_run_bag(bag)
    assert snn_nav(['analyze', str(bag), '--out', str(tmp_path / 'out')]) == 0
    summary = json.loads((tmp_path / 'out' / 'summary.json').read_text())
    assert summary['trials'] == EXPECTED_TRIALS        # republished steps counted once
    assert (summary['sr_learning'], summary['sr_testing']) == (0.0, 1.0)
    assert (summary['nmv_learning'], summary['nmv_testing']) == (1.0, 2.0)
    assert summary['scenario'] == 1 and summary['complete']
    assert summary['trials_planned'] == 3       # the third had not ended
    for figure in ('trajectories.png', 'rewards.png', 'motor_rates.png'):
        assert (tmp_path / 'out' / figure).read_bytes()[:4] == PNG_MAGIC
    printed = capsys.readouterr().out
    assert "note: the bag holds 2 of the run's 3 trials" in printed
    assert 'SR learning 0%, testing 100%; N_mv learning 1.00, testing 2.00' in printed


def test_reward_and_motor_series_come_from_the_bag(tmp_path):
    bag = tmp_path / 'run.mcap'
    write_run_bag(bag)
    analysis = analyze(bag)
    times_s, rewards = analysis.rewards
    assert list(times_s) == [float(k) for k in range(8)]      # one per step, at its sim time
    assert list(rewards[3]) == [0.75 + 0.125 * group for group in range(12)]
    assert list(analysis.motor_rates[1][:, 0]) == [10.0 + k for k in range(8)]
    assert analysis.trial_ends_s == [3.0, 6.0]


def test_a_larger_movement_threshold_counts_fewer_moves(tmp_path):
    bag = tmp_path / 'run.mcap'
    write_run_bag(bag)
    trials = analyze(bag, movement_threshold_deg=10.0).summary['trials']
    assert [t['steering_moves'] for t in trials] == [0, 2]


def test_the_bag_s_own_movement_threshold_counts_and_the_option_overrides_it(tmp_path):
    bag = tmp_path / 'run.mcap'
    write_run_bag(bag, movement_threshold_deg=10.0)
    summary = analyze(bag).summary
    assert [t['steering_moves'] for t in summary['trials']] == [0, 2]
    assert (summary['movement_threshold_deg'], summary['movement_threshold_source']) == \
        (10.0, '/trial/state')
    overridden = analyze(bag, movement_threshold_deg=1.0).summary
    assert [t['steering_moves'] for t in overridden['trials']] == [1, 2]
    assert overridden['movement_threshold_source'] == 'option'


def test_a_bag_without_its_threshold_counts_above_1_deg_and_says_so(tmp_path, capsys):
    bag = tmp_path / 'old.mcap'
    write_run_bag(bag, movement_threshold_deg=None)
    assert snn_nav(['analyze', str(bag), '--out', str(tmp_path / 'out')]) == 0
    summary = json.loads((tmp_path / 'out' / 'summary.json').read_text())
    assert summary['trials'] == EXPECTED_TRIALS
    assert (summary['movement_threshold_deg'], summary['movement_threshold_source']) == \
        (1.0, 'default')
    assert 'does not record its movement threshold' in capsys.readouterr().out


def test_a_bag_cut_short_is_analysed_as_far_as_it_goes(tmp_path, capsys):
    whole, cut = tmp_path / 'whole.mcap', tmp_path / 'cut.mcap'
    write_run_bag(whole)
    data = whole.read_bytes()
    cut.write_bytes(data[:-200])                      # the summary and footer are gone
    assert snn_nav(['analyze', str(cut), '--out', str(tmp_path / 'out')]) == 0
    assert 'has no summary (the recording was cut short)' in capsys.readouterr().out
    assert json.loads((tmp_path / 'out' / 'summary.json').read_text())['trials'] \
        == EXPECTED_TRIALS


def test_a_bag_recorded_in_a_namespace_analyses_as_one_recorded_in_the_root(tmp_path):
    root, spaced = tmp_path / 'root.mcap', tmp_path / 'spaced.mcap'
    write_run_bag(root)
    write_run_bag(spaced, namespace='/lab/robot_2')
    summary, spaced_summary = analyze(root).summary, analyze(spaced).summary
    assert spaced_summary['trials'] == EXPECTED_TRIALS
    assert spaced_summary['movement_threshold_source'] == '/trial/state'
    assert {**spaced_summary, 'bag': None} == {**summary, 'bag': None}


def test_a_bag_of_two_namespaced_sessions_asks_for_one(tmp_path, capsys):
    bag = tmp_path / 'two.mcap'
    with BagWriter(bag) as writer:
        for namespace in ('/a', '/b'):
            writer.add_topic(f'{namespace}/scenario/map', 'std_msgs/msg/String')
    assert snn_nav(['analyze', str(bag), '--out', str(tmp_path / 'out')]) == 2
    assert 'holds the sessions of namespaces /a, /b' in capsys.readouterr().err


def test_bags_that_cannot_be_analysed_say_why(tmp_path, capsys):
    not_a_bag = tmp_path / 'notes.mcap'
    not_a_bag.write_text('not a bag')
    assert snn_nav(['analyze', str(not_a_bag), '--out', str(tmp_path / 'a')]) == 2
    assert f'snn-nav analyze: bag {not_a_bag}: not an MCAP file' in capsys.readouterr().err
    no_map = tmp_path / 'no_map.mcap'
    with BagWriter(no_map) as bag:
        bag.add_topic('/odom', 'nav_msgs/msg/Odometry')
    assert snn_nav(['analyze', str(no_map), '--out', str(tmp_path / 'b')]) == 2
    assert 'has no /scenario/map message' in capsys.readouterr().err
    cut_odom = tmp_path / 'cut_odom.mcap'           # a malformed message: its reader names it
    scenario_text = (resources.files('sim_node') / 'scenarios' / 'scenario1.yaml').read_text()
    with BagWriter(cut_odom) as bag:
        for topic, type_name in (('/scenario/map', 'std_msgs/msg/String'),
                                 ('/odom', 'nav_msgs/msg/Odometry')):
            bag.add_topic(topic, type_name)
        bag.write('/scenario/map', m.text_cdr(scenario_text), 0)
        bag.write('/odom', m.odom_cdr((10.0, 20.0, 0.0), 0.0, 0.15, 1.0, 5)[:60], 5)
    assert snn_nav(['analyze', str(cut_odom), '--out', str(tmp_path / 'c')]) == 2
    assert (f'snn-nav analyze: bag {cut_odom}: nav_msgs/Odometry on /odom: truncated'
            in capsys.readouterr().err)


def test_the_sample_bag_gives_the_result_its_run_wrote():
    """bags/sample.result.json is the result.json of the launch that recorded the sample."""
    summary = analyze(SAMPLE).summary
    result = json.loads(SAMPLE.with_suffix('.result.json').read_text())
    assert {key: summary[key] for key in RESULT_KEYS} == {key: result[key] for key in RESULT_KEYS}
    assert len(summary['trials']) == 9 and SAMPLE.stat().st_size < 5 * 2**20


def test_a_recorded_launch_analyses_to_the_result_it_printed(tmp_path, ros_domain):
    out, bag = tmp_path / 'run', tmp_path / 'run.mcap'
    launch = subprocess.run(
        [sys.executable, str(ROOT / 'launch_scripts' / 'run_experiment.py'), '--method', 'S4',
         '--scenario', '1', '--seed', '3', '--learn', '1', '--test', '1', '--out', str(out),
         '--record', str(bag), '--no-graph-check'],
        cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert launch.returncode == 0, launch.stderr[-2000:]
    result = json.loads((out / 'result.json').read_text())
    printed = next(line for line in launch.stderr.splitlines()
                   if '[conductor]: SR learning' in line)
    assert printed.endswith(f'SR learning {result["sr_learning"]}, testing '
                            f'{result["sr_testing"]}')
    summary = analyze(bag).summary
    assert {key: summary[key] for key in RESULT_KEYS} == {key: result[key] for key in RESULT_KEYS}
    assert summary['movement_threshold_source'] == '/trial/state'   # the conductor's
