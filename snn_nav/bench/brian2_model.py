"""The benchmark's S4 network in Brian2, run by `snn-nav bench` in .venv-bench.

The same model as snn_nav's engine, from the same arrays (signs, bounds, initial weights,
per-synapse rewards, and the engine's own input spikes, written by the bench to an
.npz): LIF neurons frozen while refractory, delta synapses, Florian's traces per neuron,
z per synapse decaying continuously (clock-driven), and at the end of each window
M-RM-STDP on magnitudes with the window's integral of z, as Brian2 code. Three of
Brian's semantics need care to be the engine's:
- Refractoriness: Brian holds a neuron while timestep(t - lastspike) < timestep(refractory),
  which counts the spike's own step; the engine holds it for refractory_steps steps
  *after* that one. So Brian's period is refractory_steps + 1 steps (refractory_steps + 0.5
  brings a neuron back one step early: hidden 34.7 against the engine's 33.1 Hz).
- Order within a step (the engine's: input, hidden, motor; no synaptic delay; pre events
  read P- before this step's post spikes, post events read P+ after this step's pre
  spikes): every threshold, reset and pathway runs in the 'synapses' slot in that order,
  after the state updates of 'groups'.
- The window's update: a regular operation runs at t = 0 too, so an update at the *end*
  of steps 0, N, 2N... closes windows one step late and gives window k window k + 1's
  reward. Here it runs at the *start* of steps 0, N, 2N..., closing the window before
  (the one at t = 0 closes an empty window: z = 0, nothing changes), with the reward of
  that window's parity; so a run lasts one step more than its windows, a step without
  input spikes, so without spikes.
The input spikes are the engine's (its Poisson draws from the bench's seed), replayed by
a SpikeGeneratorGroup onto input neurons that carry P+: the two sides then run the same
spikes, so their spike counts can agree exactly, not just in distribution.

Run: `.venv-bench/bin/python snn_nav/bench/brian2_model.py NETWORK.npz RESULTS.npz
--target cython` (or cpp_standalone); prints one JSON line (timings) and writes each
run's spike counts and final magnitudes to RESULTS.npz. brian2 is imported in main()
only, so this file imports in .venv.
"""
import argparse
import json
import sys
import tempfile
import time

import numpy as np

TARGETS = ('cython', 'cpp_standalone')
RUNS = ('plasticity_off', 'timed')


def build(b2, data):
    """The Network, its two Synapses and the hidden and motor spike counters."""
    ms = b2.ms
    dt_ms = float(data['dt_ms'])
    b2.defaultclock.dt = dt_ms * ms
    namespace = {name: float(data[name]) for name in (
        'v_rest', 'v_th', 'v_reset', 'a_plus', 'a_minus', 'tau_z_ms')}
    namespace.update({name: float(data[f'{name}_ms']) * ms for name in (
        'tau_m', 'tau_plus', 'tau_minus', 'tau_z', 'window')})
    refractory = (int(data['refractory_steps']) + 1) * dt_ms * ms    # see the docstring
    membrane = 'dv/dt = -(v - v_rest) / tau_m : 1 (unless refractory)\n'
    trace_plus = 'dp_plus/dt = -p_plus / tau_plus : 1\n'
    trace_minus = 'dp_minus/dt = -p_minus / tau_minus : 1\n'
    n_input, n_hidden = data['m_ih'].shape
    spikes = b2.SpikeGeneratorGroup(n_input, data['input_neurons'],
                                    data['input_steps'] * dt_ms * ms)
    inputs = b2.NeuronGroup(n_input, trace_plus + 'arrived : 1', threshold='arrived > 0',
                            reset='arrived = 0; p_plus += a_plus', method='exact',
                            namespace=namespace)
    relay = b2.Synapses(spikes, inputs, on_pre='arrived_post = 1')
    relay.connect(j='i')
    hidden = b2.NeuronGroup(n_hidden, membrane + trace_plus + trace_minus,
                            threshold='v >= v_th',
                            reset='v = v_reset; p_plus += a_plus; p_minus += a_minus',
                            refractory=refractory, method='exact', namespace=namespace)
    motor = b2.NeuronGroup(2, membrane + trace_minus, threshold='v >= v_th',
                           reset='v = v_reset; p_minus += a_minus', refractory=refractory,
                           method='exact', namespace=namespace)
    hidden.v = namespace['v_rest']
    motor.v = namespace['v_rest']
    # z's window integral is tau_z (z(t0) + sum of jumps - z(t1)), exactly, from the
    # jumps summed as they happen; r_even / r_odd: the reward of even / odd windows.
    model = '''m : 1
               w_sign : 1 (constant)
               bound : 1 (constant)
               r_even : 1 (constant)
               r_odd : 1 (constant)
               gamma : 1 (shared, constant)
               dz/dt = -z / tau_z : 1 (clock-driven)
               z_start : 1
               z_jumps : 1'''
    on_pre = ('v_post += w_sign * m * int(not_refractory_post); '
              'z += p_minus_post; z_jumps += p_minus_post')
    on_post = 'z += p_plus_pre; z_jumps += p_plus_pre'
    # At the start of step k N (N steps a window), window k - 1 ends: its parity is k's
    # other one.
    update = '''window_parity = int(t / window + 0.5) % 2
                r = r_odd + (r_even - r_odd) * window_parity
                m = clip(m * exp(gamma * r * tau_z_ms * (z_start + z_jumps - z)), 0, bound)
                z_start = z
                z_jumps = 0'''
    hidden_motor = data['hidden_motor']
    projections = (
        ('ih', inputs, hidden, np.repeat(np.arange(n_input), n_hidden),
         np.tile(np.arange(n_hidden), n_input), data['sign_input']),
        ('ho', hidden, motor, np.arange(n_hidden), hidden_motor, data['sign_hidden']))
    synapses = []
    for name, source, target, pre, post, sign_pre in projections:
        syn = b2.Synapses(source, target, model, on_pre=on_pre, on_post=on_post,
                          method='exact', namespace=namespace, name=f'syn_{name}')
        syn.connect(i=pre, j=post)                  # in this order, the results' order
        syn.m = data[f'm_{name}'][pre, post]
        syn.w_sign = sign_pre[pre]
        syn.bound = data[f'bound_{name}'][pre, post]
        syn.r_even = data[f'reward_{name}_0'][pre, post]
        syn.r_odd = data[f'reward_{name}_1'][pre, post]
        syn.gamma = float(data['gamma'])
        syn.run_regularly(update, dt=namespace['window'], when='start', name=f'update_{name}')
        synapses.append(syn)
    syn_ih, syn_ho = synapses
    sequence = (relay.pre, inputs.thresholder['spike'], inputs.resetter['spike'],
                syn_ih.pre, hidden.thresholder['spike'], syn_ih.post, hidden.resetter['spike'],
                syn_ho.pre, motor.thresholder['spike'], syn_ho.post, motor.resetter['spike'])
    for order, obj in enumerate(sequence):
        obj.when, obj.order = 'synapses', order
    counters = (b2.SpikeMonitor(hidden, record=False), b2.SpikeMonitor(motor, record=False))
    network = b2.Network(spikes, inputs, relay, hidden, motor, syn_ih, syn_ho, *counters)
    return network, synapses, counters


def outcome(synapses, counters):
    """A run's spike counts and final magnitudes (in the bench's synapse order)."""
    return {'hidden_spikes': int(counters[0].num_spikes),
            'motor_spikes': int(counters[1].num_spikes),
            'm_ih': np.array(synapses[0].m[:]), 'm_ho': np.array(synapses[1].m[:])}


def run_cython(b2, data, duration, repeats):
    """Both runs in the cython runtime: the plasticity-off run first (it compiles every
    code object), then the timed runs, each from the initial state."""
    network, synapses, counters = build(b2, data)
    network.store('initial')
    for syn in synapses:
        syn.gamma = 0.0                              # exp(0) = 1: every m stays
    network.run(duration)
    results = {'plasticity_off': outcome(synapses, counters)}
    runs = []
    for _ in range(repeats):
        network.restore('initial')
        start = time.perf_counter()
        network.run(duration)
        runs.append(time.perf_counter() - start)
    results['timed'] = outcome(synapses, counters)
    return results, {'wall_s': min(runs)}


def run_cpp_standalone(b2, data, duration, repeats):
    """Both runs as one compiled program, built into a temporary directory (generation and
    compilation timed apart) and run once per run; the time is the program's own of
    its network run."""
    with tempfile.TemporaryDirectory(prefix='snn_nav_brian2_') as directory:
        b2.set_device('cpp_standalone', directory=directory, build_on_run=False)
        network, synapses, counters = build(b2, data)
        network.run(duration)
        start = time.perf_counter()
        b2.device.build(directory=directory, compile=True, run=False)
        compile_s = time.perf_counter() - start
        b2.device.run(run_args={syn.gamma: 0.0 for syn in synapses})
        results = {'plasticity_off': outcome(synapses, counters)}
        runs = []
        for _ in range(repeats):
            b2.device.run()
            runs.append(b2.device._last_run_time)
        results['timed'] = outcome(synapses, counters)
    return results, {'wall_s': min(runs), 'compile_s': compile_s}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('network', help='the .npz the bench wrote')
    parser.add_argument('results', help='the .npz to write the runs\' counts and weights to')
    parser.add_argument('--target', choices=TARGETS, default='cython')
    parser.add_argument('--repeats', type=int, default=1,
                        help='timed runs; the fastest counts')
    args = parser.parse_args(argv)
    import brian2 as b2
    with np.load(args.network, allow_pickle=False) as npz:
        data = {name: npz[name] for name in npz.files}
    simulated_s = int(data['n_steps']) * float(data['dt_ms']) / 1000.0
    duration = (int(data['n_steps']) + 1) * float(data['dt_ms']) * b2.ms
    if args.target == 'cython':
        b2.prefs.codegen.target = 'cython'
        results, timing = run_cython(b2, data, duration, args.repeats)
    else:
        results, timing = run_cpp_standalone(b2, data, duration, args.repeats)
    np.savez(args.results, **{f'{run}/{key}': value for run in RUNS
                              for key, value in results[run].items()})
    print(json.dumps({'realtime_factor': simulated_s / timing['wall_s'], **timing,
                      'repeats': args.repeats, 'simulated_s': simulated_s,
                      'target': args.target, 'brian2_version': b2.__version__}))
    return 0


if __name__ == '__main__':
    sys.exit(main())
