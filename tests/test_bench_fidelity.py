"""`snn-nav bench` compares one model: its fidelity check, and Brian2 passing it.

The Brian2 runs need `.venv-bench` (`make .venv-bench/.installed`; CI has none) and
take about a minute: each target compiles its code (cython once into its cache; the
C++ standalone program at every run).
"""
import argparse
import copy
import json

import pytest

from snn_nav.bench import engine as bench
from snn_nav.snn.rewards import GROUP_NAMES

SECONDS = 2.0
needs_bench_venv = pytest.mark.skipif(
    not bench.BENCH_PYTHON.exists(),
    reason=f'{bench.BENCH_PYTHON} not built (`make .venv-bench/.installed`): no Brian2 here')


@pytest.fixture(scope='module')
def engine_runs():
    """A short plasticity-off and plasticity-on run of the bench's engine, as fidelity
    sees them."""
    runs = {}
    for run, learning in (('plasticity_off', False), ('timed', True)):
        agent, windows = bench.engine_run(SECONDS, learning)
        runs[run] = {'engine': bench.engine_figures(agent, windows, SECONDS)}
    return runs


def with_peer(engine_runs, change):
    """engine_runs with a peer 'brian2_x' that is the engine's figures, then `change`d."""
    runs = copy.deepcopy(engine_runs)
    for sides in runs.values():
        sides['brian2_x'] = copy.deepcopy(sides['engine'])
    change(runs)
    return runs


def test_fidelity_passes_the_same_figures_and_a_rate_within_tolerance(engine_runs):
    def slightly_faster(runs):
        runs['timed']['brian2_x']['motor_rate_hz'] *= 1.015
    assert bench.fidelity_failures(with_peer(engine_runs, slightly_faster)) == []


def test_fidelity_names_a_rate_off_by_more_than_the_tolerance(engine_runs):
    def faster(runs):
        runs['plasticity_off']['brian2_x']['hidden_rate_hz'] *= 1.03
    failures = bench.fidelity_failures(with_peer(engine_runs, faster))
    assert len(failures) == 1
    assert failures[0].startswith('plasticity_off: brian2_x hidden_rate_hz')


def test_fidelity_names_a_group_whose_weights_move_the_other_way(engine_runs):
    changes = engine_runs['timed']['engine']['mean_weight_change_mv']
    assert all(changes[name] != 0 for name in GROUP_NAMES)      # plasticity did act
    assert not any(engine_runs['plasticity_off']['engine']['mean_weight_change_mv'].values())

    def reversed_group(runs):
        peer = runs['timed']['brian2_x']['mean_weight_change_mv']
        peer['right/hidI_motor'] = -peer['right/hidI_motor']
    failures = bench.fidelity_failures(with_peer(engine_runs, reversed_group))
    assert len(failures) == 1
    assert failures[0].startswith('timed: brian2_x right/hidI_motor mean weight change')


def bench_args(tmp_path):
    return argparse.Namespace(ros=False, seconds=SECONDS, no_brian2=False,
                              json=str(tmp_path / 'bench.json'))


@needs_bench_venv
def test_both_brian2_targets_run_the_engines_model(tmp_path, capsys):
    assert bench.cli_bench(bench_args(tmp_path)) == 0
    figures = json.loads((tmp_path / 'bench.json').read_text())
    fidelity = figures['fidelity']
    assert fidelity['passed'] and fidelity['failures'] == []
    for run in bench.FIDELITY_RUNS:
        assert set(fidelity['runs'][run]) == {'engine', 'brian2_cython',
                                              'brian2_cpp_standalone'}
    # The same input spikes and the same model: the same spikes, one by one.
    for sides in fidelity['runs'].values():
        counts = {(side['hidden_spikes'], side['motor_spikes']) for side in sides.values()}
        assert len(counts) == 1
    for key in ('ratio', 'ratio_cpp_standalone', 'brian2_realtime_factor',
                'brian2_cpp_standalone_realtime_factor'):
        assert figures[key] > 0
    assert figures['brian2_cpp_standalone']['compile_s'] > 0
    assert 'FAILED' not in capsys.readouterr().out


@needs_bench_venv
def test_a_brian2_model_back_one_step_early_from_refractoriness_fails(tmp_path, monkeypatch,
                                                                         capsys):
    """refractory_steps + 0.5 steps, as the model had: Brian's period includes the spike's
    own step, so neurons fire again one step early and faster than the engine's."""
    fixed = "refractory = (int(data['refractory_steps']) + 1) * dt_ms * ms"
    source = bench.BRIAN2_SCRIPT.read_text()
    assert fixed in source
    early = tmp_path / 'brian2_model_early.py'
    early.write_text(source.replace(fixed, fixed.replace('+ 1)', '+ 0.5)')))
    monkeypatch.setattr(bench, 'BRIAN2_SCRIPT', early)
    monkeypatch.setattr(bench, 'BRIAN2_TARGETS', ('cython',))
    assert bench.cli_bench(bench_args(tmp_path)) == 1
    out = capsys.readouterr().out
    assert 'FAILED: not the same model' in out
    fidelity = json.loads((tmp_path / 'bench.json').read_text())['fidelity']
    assert not fidelity['passed']
    for run in bench.FIDELITY_RUNS:
        brian2 = fidelity['runs'][run]['brian2_cython']
        engine = fidelity['runs'][run]['engine']
        assert brian2['motor_rate_hz'] > 1.02 * engine['motor_rate_hz']
        assert f'{run}: brian2_cython motor_rate_hz' in out
