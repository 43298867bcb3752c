"""Poisson input spikes for one window, and the spike-train format every layer uses.

A spike train over a window of n_steps is CSR by step: the neurons firing at step s are
`neurons[ptr[s]:ptr[s + 1]]`, in increasing order. Input neurons fire at each step with
probability p = rate * dt (Brian's PoissonGroup). Instead of one uniform per neuron and
step, the gaps between spikes are drawn: floor(E / lambda) + 1 with E standard
exponential and lambda = -log(1 - p) is geometric with parameter p, exactly the gap of
Bernoulli(p) steps, so a window costs about one draw per spike.
"""
import math

import numpy as np
from numba import njit

SIGMAS_OF_MARGIN = 3.0     # a neuron's first block of gaps covers its window this reliably


@njit(cache=True)
def _spike_times_from_gaps(exponentials, offsets, inv_lambda, start, n_steps, times):
    """Spike times start + cumulative geometric gaps, written into `times` (-1 unused).

    Neuron a owns exponentials[offsets[a]:offsets[a + 1]] and the same slots of `times`.
    Returns each neuron's last time reached; one below n_steps means the neuron used up
    its draws before the window ended.
    """
    last = start.copy()
    for a in range(offsets.size - 1):
        t = start[a]
        for c in range(offsets[a], offsets[a + 1]):
            t += int(math.floor(exponentials[c] * inv_lambda[a])) + 1
            if t >= n_steps:
                break
            times[c] = t
        last[a] = t
    return last


@njit(cache=True)
def _csr_by_step(times, offsets, owners, n_steps):
    """Counting sort of the valid (>= 0) times, neuron by neuron, into CSR by step."""
    ptr = np.zeros(n_steps + 1, dtype=np.int64)
    for t in times:
        if t >= 0:
            ptr[t + 1] += 1
    for s in range(n_steps):
        ptr[s + 1] += ptr[s]
    fill = ptr[:-1].copy()
    out = np.empty(ptr[n_steps], dtype=np.int64)
    for a in range(offsets.size - 1):
        for c in range(offsets[a], offsets[a + 1]):
            t = times[c]
            if t >= 0:
                out[fill[t]] = owners[a]
                fill[t] += 1
    return ptr, out


def _draw_times(expected_counts, inv_lambda, start, n_steps, rng, margin):
    """One block of gaps per neuron, sized to its expected spike count plus a margin."""
    if margin is None:
        sizes = np.full(expected_counts.size, n_steps, dtype=np.int64)
    else:
        sizes = np.ceil(expected_counts + margin * np.sqrt(expected_counts) + 4).astype(np.int64)
    offsets = np.r_[0, np.cumsum(sizes)]
    times = np.full(offsets[-1], -1, dtype=np.int64)
    last = _spike_times_from_gaps(rng.standard_exponential(offsets[-1]), offsets, inv_lambda,
                                  start, n_steps, times)
    return times, sizes, last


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
        inv_lambda = -1.0 / np.log1p(-p[active])        # 0 at p = 1: every step fires
    start = np.full(active.size, -1, dtype=np.int64)
    times, sizes, last = _draw_times(n_steps * p[active], inv_lambda, start, n_steps, rng,
                                     SIGMAS_OF_MARGIN)
    pending = np.flatnonzero(last < n_steps)
    if pending.size:          # a few neurons outran their block: one more, that cannot run out
        more, more_sizes, _ = _draw_times(np.zeros(pending.size),
                                          inv_lambda[pending], last[pending], n_steps, rng,
                                          None)
        times, sizes = _interleave(times, sizes, more, more_sizes, pending)
    return _csr_by_step(times, np.r_[0, np.cumsum(sizes)], active, n_steps)


def _interleave(times, sizes, more, more_sizes, pending):
    """Append each pending neuron's extra block right after its first one."""
    pieces = np.split(times, np.cumsum(sizes)[:-1])
    extra = np.split(more, np.cumsum(more_sizes)[:-1])
    sizes = sizes.copy()
    for k, a in enumerate(pending):
        pieces[a] = np.r_[pieces[a], extra[k]]
        sizes[a] += more_sizes[k]
    return np.concatenate(pieces), sizes
