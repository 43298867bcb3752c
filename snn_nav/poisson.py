"""Poisson input spikes for one window, and the spike-train format every layer uses.

A spike train over a window of n_steps is CSR by step: the neurons firing at step s are
`neurons[ptr[s]:ptr[s + 1]]`, in increasing order. Input neurons fire at each step with
probability p = rate * dt (Brian's PoissonGroup); instead of one uniform per neuron and
step, the gaps between spikes are drawn as geometric variables by inversion of
uniforms from the network's Generator, so a window costs about as many draws as spikes.
"""
import math

import numpy as np
from numba import njit

SIGMAS_OF_MARGIN = 6.0     # the first block of gaps covers a neuron's window this reliably


@njit(cache=True)
def _spike_times_from_gaps(u, log_1m_p, start, n_steps, times):
    """Spike times start + cumulative geometric gaps, written into `times` (-1 unused).

    Returns each neuron's last time reached; one below n_steps means the neuron used up
    its uniforms before the window ended.
    """
    last = start.copy()
    for a in range(u.shape[0]):
        t = start[a]
        for c in range(u.shape[1]):
            t += int(math.floor(math.log1p(-u[a, c]) / log_1m_p[a])) + 1
            if t >= n_steps:
                break
            times[a, c] = t
        last[a] = t
    return last


@njit(cache=True)
def _csr_by_step(times, neurons, n_steps):
    """Counting sort of (time, neuron) pairs, already in neuron order, into CSR by step."""
    ptr = np.zeros(n_steps + 1, dtype=np.int64)
    for t in times:
        ptr[t + 1] += 1
    for s in range(n_steps):
        ptr[s + 1] += ptr[s]
    fill = ptr[:-1].copy()
    out = np.empty(times.size, dtype=np.int64)
    for k in range(times.size):
        out[fill[times[k]]] = neurons[k]
        fill[times[k]] += 1
    return ptr, out


def poisson_spikes(rates_hz, n_steps, dt_ms, rng):
    """CSR spike train (ptr, neurons) of independent Bernoulli(rate * dt) neurons."""
    rates_hz = np.asarray(rates_hz, dtype=np.float64)
    p = rates_hz * dt_ms / 1000.0
    if np.any(~np.isfinite(p)) or np.any(p < 0) or np.any(p > 1):
        raise ValueError(f'rates_hz must be finite, >= 0 and at most 1/dt '
                         f'({1000.0 / dt_ms:g} Hz), got {rates_hz}')
    active = np.flatnonzero(p > 0)
    if active.size == 0:
        return np.zeros(n_steps + 1, dtype=np.int64), np.empty(0, dtype=np.int64)
    with np.errstate(divide='ignore'):
        log_1m_p = np.log1p(-p[active])
    expected = n_steps * float(p[active].max())
    block = int(math.ceil(expected + SIGMAS_OF_MARGIN * math.sqrt(expected) + 8))
    start = np.full(active.size, -1, dtype=np.int64)
    owners, times = [], []
    pending = np.arange(active.size)
    while pending.size:
        u = rng.random((pending.size, block))
        block_times = np.full(u.shape, -1, dtype=np.int64)
        start[pending] = _spike_times_from_gaps(u, log_1m_p[pending], start[pending], n_steps,
                                                block_times)
        used = block_times >= 0
        owners.append(np.broadcast_to(active[pending][:, None], u.shape)[used])
        times.append(block_times[used])
        pending = pending[start[pending] < n_steps]
        block = n_steps
    neurons, spike_times = np.concatenate(owners), np.concatenate(times)
    if len(owners) > 1:
        order = np.lexsort((spike_times, neurons))
        neurons, spike_times = neurons[order], spike_times[order]
    return _csr_by_step(spike_times, neurons, n_steps)
