"""`snn-nav bench`: the SNN engine's real-time factor, side by side with Brian2-cython.

Both run the S4 network with plasticity on for the same simulated time, every input
group at 50 Hz, from the same initial weights, with the reward alternating between two
routed values window by window (so every window's update does real work). The engine's
first window (numba compilation or cache load) and Brian2's first run (cython
compilation) are excluded. Both are single-threaded: one core each, one after the other,
so a busy machine slows both alike and the ratio is the figure to read; each figure is
the best of REPEATS timed runs (as timeit does), the least disturbed by other jobs.
"""
import json
import math
import os
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from snn_nav.snn.agent import SNNAgent
from snn_nav.snn.config import snn_config
from snn_nav.snn.rewards import route

METHOD = 'S4'
INPUT_RATE_HZ = 50.0
SEED = 0
REPEATS = 3
REPO = Path(__file__).resolve().parents[2]
BENCH_PYTHON = REPO / '.venv-bench' / 'bin' / 'python'     # `make bench` builds it
BRIAN2_SCRIPT = Path(__file__).with_name('brian2_model.py')
BRIAN2_TARGET = 'cython'


def bench_setup():
    """The benchmark's agent and its two alternating per-group rewards."""
    agent = SNNAgent(snn_config(METHOD), np.random.default_rng(SEED))
    return agent, (route(1.0, -1.0), route(-1.0, 1.0))


def engine_realtime_factor(seconds):
    """Simulated seconds per wall second of the engine, best of REPEATS (and what it ran)."""
    agent, rewards = bench_setup()
    rates_hz = np.full(7, INPUT_RATE_HZ)
    agent.run_window(rates_hz, rewards[0], True)              # compile or load the cache
    window_s = agent.cfg.simulation.window_ms / 1000.0
    n_windows = max(1, math.ceil(seconds / window_s))
    runs = []
    for _ in range(REPEATS):
        agent, rewards = bench_setup()
        motor_spikes = hidden_spikes = 0
        start_wall, start_cpu = time.perf_counter(), time.process_time()
        for k in range(n_windows):
            window = agent.run_window(rates_hz, rewards[k % 2], True)
            motor_spikes += window.motor_train[1].size
            hidden_spikes += window.hidden_train[1].size
        runs.append((time.perf_counter() - start_wall, time.process_time() - start_cpu))
    wall_s, cpu_s = min(runs)
    simulated_s = n_windows * window_s
    return {'realtime_factor': simulated_s / wall_s, 'cpu_realtime_factor': simulated_s / cpu_s,
            'simulated_s': simulated_s, 'window_ms': agent.cfg.simulation.window_ms,
            'ms_per_window': 1e3 * wall_s / n_windows, 'repeats': REPEATS,
            'hidden_rate_hz': hidden_spikes / simulated_s / agent.layout.n_hidden,
            'motor_rate_hz': motor_spikes / simulated_s / 2}


def brian2_arrays(path):
    """Everything the Brian2 model needs, from the engine's own layout (same network)."""
    agent, rewards = bench_setup()
    cfg, layout = agent.cfg, agent.layout
    arrays = {
        'm_ih': agent.m_ih, 'm_ho': agent.m_ho, 'bound_ih': layout.bound_ih_mv,
        'bound_ho': layout.bound_ho_mv, 'sign_input': layout.sign_input,
        'sign_hidden': layout.sign_hidden, 'hidden_motor': layout.hidden_motor,
        'dt_ms': cfg.simulation.dt_ms, 'window_ms': cfg.simulation.window_ms,
        'tau_m_ms': cfg.neuron.tau_m_ms, 'v_rest': cfg.neuron.v_rest_mv,
        'v_th': cfg.neuron.v_th_mv, 'v_reset': cfg.neuron.v_reset_mv,
        'refractory_steps': agent.lif.refractory_steps,
        'tau_plus_ms': cfg.plasticity.tau_plus_ms, 'tau_minus_ms': cfg.plasticity.tau_minus_ms,
        'tau_z_ms': cfg.plasticity.tau_z_ms, 'a_plus': cfg.plasticity.a_plus_mv,
        'a_minus': cfg.plasticity.a_minus_mv, 'gamma': cfg.plasticity.gamma,
        'rate_hz': INPUT_RATE_HZ, 'seed': SEED,
    }
    for k, reward in enumerate(rewards):
        per_group = np.append(reward, 0.0)
        arrays[f'reward_ih_{k}'] = per_group[layout.group_ih]
        arrays[f'reward_ho_{k}'] = per_group[layout.group_ho]
    np.savez(path, **arrays)


def brian2_realtime_factor(seconds):
    """Brian2's figures from its own venv, or None (with the reason) if it is not built."""
    if not BENCH_PYTHON.exists():
        return None, f'{BENCH_PYTHON} not found: `make bench` builds it'
    with tempfile.TemporaryDirectory() as folder:
        arrays = Path(folder) / 'network.npz'
        brian2_arrays(arrays)
        # Brian2 must not import the numpy 2.4 venv's packages; its cache goes in `folder`.
        env = {k: v for k, v in os.environ.items() if k != 'PYTHONPATH'}
        run = subprocess.run([str(BENCH_PYTHON), str(BRIAN2_SCRIPT), str(arrays),
                              '--seconds', str(seconds), '--repeats', str(REPEATS)],
                             capture_output=True, text=True,
                             env=env, cwd=folder)
    if run.returncode != 0:
        return None, f'Brian2 failed (exit {run.returncode}): {run.stderr[-2000:]}'
    return json.loads(run.stdout.strip().splitlines()[-1]), None


def cli_bench(args):
    if args.ros:
        # The ROS-in-the-loop benchmark (ROS engineer's module).
        from snn_nav.bench.ros import cli_bench_ros
        return cli_bench_ros(args)
    if args.seconds <= 0:
        raise SystemExit(f'snn-nav bench: --seconds must be > 0, got {args.seconds}')
    engine = engine_realtime_factor(args.seconds)
    print(f'snn_nav engine, {METHOD}, plasticity on, inputs {INPUT_RATE_HZ:g} Hz, '
          f'{engine["simulated_s"]:g} s simulated: {engine["realtime_factor"]:.0f}x real time '
          f'({engine["ms_per_window"]:.2f} ms per {engine["window_ms"]:g} ms window; '
          f'{engine["cpu_realtime_factor"]:.0f}x per CPU second; hidden '
          f'{engine["hidden_rate_hz"]:.0f} Hz, motor {engine["motor_rate_hz"]:.0f} Hz)')
    figures = {'realtime_factor': engine['realtime_factor'], 'brian2_realtime_factor': None,
               'brian2_target': BRIAN2_TARGET, 'ratio': None, 'engine': engine,
               'load_average_1min': os.getloadavg()[0]}
    if not args.no_brian2:
        brian2, problem = brian2_realtime_factor(args.seconds)
        if brian2 is None:
            print(f'Brian2 comparison skipped: {problem}')
        else:
            figures.update(brian2_realtime_factor=brian2['realtime_factor'], brian2=brian2,
                           ratio=engine['realtime_factor'] / brian2['realtime_factor'])
            print(f'Brian2 {brian2["brian2_version"]} ({brian2["target"]}), same model: '
                  f'{brian2["realtime_factor"]:.1f}x real time; '
                  f'engine / Brian2 = {figures["ratio"]:.0f}x')
    print(f'(load average {figures["load_average_1min"]:.1f} on {os.cpu_count()} CPUs)')
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2))
    return 0
