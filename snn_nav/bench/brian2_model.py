"""The benchmark's S4 network in Brian2 (cython target), run by `snn-nav bench` in .venv-bench.

The same model as snn_nav's engine, from the same arrays (signs, bounds, initial weights,
per-synapse rewards, written by bench.py to an .npz): LIF neurons frozen while
refractory, delta synapses, Florian's traces per neuron, z per synapse decaying
continuously (clock-driven), and weights updated at the end of each window by
M-RM-STDP on magnitudes with the window's integral of z. The schedule reproduces the
engine's order within a step (input, hidden, motor; pre events before post spikes; no
synaptic delay).

Run: `.venv-bench/bin/python snn_nav/bench/brian2_model.py ARRAYS.npz`; prints one JSON line.
brian2 is imported in main() only, so this file imports in .venv (without brian2).
"""
import argparse
import json
import sys
import time

import numpy as np


def build(b2, data):
    """The Network and the objects the window update needs."""
    ms = b2.ms
    dt_ms = float(data['dt_ms'])
    b2.defaultclock.dt = dt_ms * ms
    namespace = {name: float(data[name]) for name in (
        'v_rest', 'v_th', 'v_reset', 'a_plus', 'a_minus')}
    namespace.update({name: float(data[f'{name}_ms']) * ms for name in (
        'tau_m', 'tau_plus', 'tau_minus', 'tau_z')})
    namespace['rate'] = float(data['rate_hz']) * b2.Hz
    # Brian's refractory time is "t - lastspike < refractory": steps + 0.5 freezes exactly
    # the engine's refractory steps.
    refractory = (float(data['refractory_steps']) + 0.5) * dt_ms * ms
    membrane = 'dv/dt = -(v - v_rest) / tau_m : 1 (unless refractory)\n'
    trace_plus = 'dp_plus/dt = -p_plus / tau_plus : 1\n'
    trace_minus = 'dp_minus/dt = -p_minus / tau_minus : 1\n'
    n_input, n_hidden = data['m_ih'].shape
    inputs = b2.NeuronGroup(n_input, trace_plus, threshold='rand() < rate * dt',
                            reset='p_plus += a_plus', method='exact', namespace=namespace)
    hidden = b2.NeuronGroup(n_hidden, membrane + trace_plus + trace_minus,
                            threshold='v >= v_th',
                            reset='v = v_reset; p_plus += a_plus; p_minus += a_minus',
                            refractory=refractory, method='exact', namespace=namespace)
    motor = b2.NeuronGroup(2, membrane + trace_minus, threshold='v >= v_th',
                           reset='v = v_reset; p_minus += a_minus', refractory=refractory,
                           method='exact', namespace=namespace)
    hidden.v = namespace['v_rest']
    motor.v = namespace['v_rest']
    # z decays continuously (clock-driven); its window integral is tau_z (z(t0) + sum of
    # jumps - z(t1)), exactly, from the jumps summed as they happen.
    model = '''m : 1
               w_sign : 1 (constant)
               dz/dt = -z / tau_z : 1 (clock-driven)
               z_start : 1
               z_jumps : 1'''
    on_pre = ('v_post += w_sign * m * int(not_refractory_post); '
              'z += p_minus_post; z_jumps += p_minus_post')
    on_post = 'z += p_plus_pre; z_jumps += p_plus_pre'
    syn_ih = b2.Synapses(inputs, hidden, model, on_pre=on_pre, on_post=on_post,
                         method='exact', namespace=namespace)
    syn_ih.connect()                                     # i = pre, j = post, pre-major
    syn_ih.m = data['m_ih'].ravel()
    syn_ih.w_sign = np.repeat(data['sign_input'], n_hidden)
    hidden_motor = data['hidden_motor']
    syn_ho = b2.Synapses(hidden, motor, model, on_pre=on_pre, on_post=on_post,
                         method='exact', namespace=namespace)
    syn_ho.connect(i=np.arange(n_hidden), j=hidden_motor)
    syn_ho.m = data['m_ho'][np.arange(n_hidden), hidden_motor]
    syn_ho.w_sign = data['sign_hidden']
    # The engine's order within a step, after the state updates of 'groups'.
    inputs.thresholder['spike'].when, inputs.thresholder['spike'].order = 'thresholds', 0
    inputs.resetter['spike'].when, inputs.resetter['spike'].order = 'thresholds', 1
    sequence = (syn_ih.pre, hidden.thresholder['spike'], syn_ih.post, hidden.resetter['spike'],
                syn_ho.pre, motor.thresholder['spike'], syn_ho.post, motor.resetter['spike'])
    for order, obj in enumerate(sequence):
        obj.when, obj.order = 'synapses', order
    rewards = [(data[f'reward_ih_{k}'].ravel(), data[f'reward_ho_{k}'][np.arange(n_hidden),
                                                                          hidden_motor])
               for k in range(2)]
    bounds = (data['bound_ih'].ravel(), data['bound_ho'][np.arange(n_hidden), hidden_motor])
    gamma, tau_z_ms = float(data['gamma']), float(data['tau_z_ms'])
    windows = {'count': 0}

    @b2.network_operation(dt=float(data['window_ms']) * ms, when='end')
    def update_weights():
        """M-RM-STDP on magnitudes with the window's integral of z, then clip."""
        reward = rewards[windows['count'] % 2]
        windows['count'] += 1
        for syn, r, bound in zip((syn_ih, syn_ho), reward, bounds):
            z = syn.z[:]
            integral = tau_z_ms * (syn.z_start[:] + syn.z_jumps[:] - z)
            syn.m[:] = np.clip(syn.m[:] * np.exp(gamma * r * integral), 0.0, bound)
            syn.z_start[:] = z
            syn.z_jumps[:] = 0.0

    network = b2.Network(inputs, hidden, motor, syn_ih, syn_ho, update_weights)
    return network, motor


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('arrays', help='the .npz bench.py wrote')
    parser.add_argument('--seconds', type=float, default=20.0, help='simulated seconds to time')
    parser.add_argument('--warmup-seconds', type=float, default=1.0,
                        help='simulated first (compiles the code; not timed)')
    parser.add_argument('--repeats', type=int, default=1,
                        help='timed runs of --seconds each; the best counts')
    args = parser.parse_args(argv)
    import brian2 as b2
    b2.prefs.codegen.target = 'cython'
    with np.load(args.arrays, allow_pickle=False) as npz:
        data = {name: npz[name] for name in npz.files}
    b2.seed(int(data['seed']))
    network, motor = build(b2, data)
    counter = b2.SpikeMonitor(motor)
    network.add(counter)
    network.run(args.warmup_seconds * b2.second)
    runs = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        network.run(args.seconds * b2.second)
        runs.append(time.perf_counter() - start)
    wall_s = min(runs)
    print(json.dumps({'realtime_factor': args.seconds / wall_s, 'wall_s': wall_s,
                      'repeats': args.repeats,
                      'simulated_s': args.seconds, 'target': b2.prefs.codegen.target,
                      'brian2_version': b2.__version__,
                      'motor_spikes': int(counter.num_spikes)}))
    return 0


if __name__ == '__main__':
    sys.exit(main())
