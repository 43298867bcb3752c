"""Leaky integrate-and-fire neurons with delta synapses (eq. 1, model.md section 3), written once.

One step of dt for a layer: a neuron out of its refractory period decays exactly
towards v_rest (v_rest + (v - v_rest) exp(-dt / tau_m), the solution of eq. 1 without
input), then adds the weights (mV) of this step's presynaptic spikes; at v >= v_th it
spikes, resets to v_reset and ignores input for the refractory steps. Layers update in
feed-forward order within a step (input, hidden, motor), so a spike reaches the next
layer in the same step (no synaptic delay). Weights are constant over a window, so the
whole window runs in one compiled call.
"""
import math

import numpy as np
from numba import njit


class LIFConstants:
    """The per-step numbers of NeuronConfig at step dt_ms, in the order lif_step takes them."""

    def __init__(self, neuron_cfg, dt_ms):
        self.decay = math.exp(-dt_ms / neuron_cfg.tau_m_ms)
        self.v_rest_mv = neuron_cfg.v_rest_mv
        self.v_th_mv = neuron_cfg.v_th_mv
        self.v_reset_mv = neuron_cfg.v_reset_mv
        self.refractory_steps = int(round(neuron_cfg.refractory_ms / dt_ms))

    @staticmethod
    def spike_buffers(n_hidden, n_motor, n_steps):
        """simulate_window's spike buffers: room for every neuron firing every step."""
        return (np.empty(n_hidden * n_steps, dtype=np.int64),
                np.empty(n_motor * n_steps, dtype=np.int64))

    def as_tuple(self):
        return (self.decay, self.v_rest_mv, self.v_th_mv, self.v_reset_mv,
                self.refractory_steps)


@njit(cache=True)
def lif_step(v, refractory_left, input_mv, decay, v_rest, v_th, v_reset, refractory_steps,
             spiked):
    """Advance one layer by one step; the indices of neurons that spiked go to `spiked`.

    Returns how many spiked. v and refractory_left are updated in place.
    """
    n_spiked = 0
    for i in range(v.size):
        if refractory_left[i] > 0:
            refractory_left[i] -= 1
            continue
        v[i] = v_rest + (v[i] - v_rest) * decay + input_mv[i]
        if v[i] >= v_th:
            v[i] = v_reset
            refractory_left[i] = refractory_steps
            spiked[n_spiked] = i
            n_spiked += 1
    return n_spiked


@njit(cache=True)
def _add_rows(weights, rows, n_rows, out):
    """out = sum of weights[rows[:n_rows]] (the input one step's spikes deliver).

    Rows are added four at a time, so `out` is read and written once per four
    (plasticity._sum_rows, alike, adds its rows strictly in order: see there why the
    two stay apart).
    """
    out[:] = 0.0
    k = 0
    while k + 4 <= n_rows:
        r0, r1, r2, r3 = weights[rows[k]], weights[rows[k + 1]], weights[rows[k + 2]], \
            weights[rows[k + 3]]
        for i in range(out.size):
            out[i] += (r0[i] + r1[i]) + (r2[i] + r3[i])
        k += 4
    while k < n_rows:
        row = weights[rows[k]]
        for i in range(out.size):
            out[i] += row[i]
        k += 1


@njit(cache=True)
def simulate_window(input_ptr, input_neurons, w_ih, w_ho, v_hidden, refractory_hidden,
                    v_motor, refractory_motor, decay, v_rest, v_th, v_reset,
                    refractory_steps, hidden_buffer, motor_buffer):
    """Run hidden and motor layers over one window driven by the input spike train.

    Returns the hidden and motor spike trains as CSR by step (ptr, neurons). The buffers
    (int64, n_neurons * n_steps each, reused across windows) hold spikes while running.
    """
    n_steps = input_ptr.size - 1
    n_hidden, n_motor = w_ih.shape[1], w_ho.shape[1]
    input_hidden = np.empty(n_hidden)
    input_motor = np.empty(n_motor)
    spiked_hidden = np.empty(n_hidden, dtype=np.int64)
    spiked_motor = np.empty(n_motor, dtype=np.int64)
    hidden_ptr = np.zeros(n_steps + 1, dtype=np.int64)
    motor_ptr = np.zeros(n_steps + 1, dtype=np.int64)
    hidden_neurons, motor_neurons = hidden_buffer, motor_buffer
    for s in range(n_steps):
        first = input_ptr[s]
        _add_rows(w_ih, input_neurons[first:], input_ptr[s + 1] - first, input_hidden)
        n_h = lif_step(v_hidden, refractory_hidden, input_hidden, decay, v_rest, v_th,
                       v_reset, refractory_steps, spiked_hidden)
        hidden_neurons[hidden_ptr[s]:hidden_ptr[s] + n_h] = spiked_hidden[:n_h]
        hidden_ptr[s + 1] = hidden_ptr[s] + n_h
        _add_rows(w_ho, spiked_hidden, n_h, input_motor)
        n_m = lif_step(v_motor, refractory_motor, input_motor, decay, v_rest, v_th,
                       v_reset, refractory_steps, spiked_motor)
        motor_neurons[motor_ptr[s]:motor_ptr[s] + n_m] = spiked_motor[:n_m]
        motor_ptr[s + 1] = motor_ptr[s] + n_m
    return (hidden_ptr, hidden_neurons[:hidden_ptr[n_steps]].copy(),
            motor_ptr, motor_neurons[:motor_ptr[n_steps]].copy())
