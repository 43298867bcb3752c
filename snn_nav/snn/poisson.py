"""Poisson input spikes for one window, and the spike-train format every layer uses.

A spike train over a window of n_steps is CSR by step: the neurons firing at step s are
`neurons[ptr[s]:ptr[s + 1]]`, in increasing order. Input neurons fire at each step with
probability p = rate * dt (Brian's PoissonGroup). Instead of one uniform per neuron and
step, the gaps between spikes are drawn: floor(E / lambda) + 1 with E standard
exponential and lambda = -log(1 - p) is geometric with parameter p, exactly the gap of
Bernoulli(p) steps, so a window costs about one draw per spike.
"""
import functools
import math

import numpy as np
from numba import njit

SIGMAS_OF_MARGIN = 3.0     # a neuron's first block of gaps covers its window this reliably


@njit(cache=True)
def _spike_times_from_gaps(exponentials, offsets, inv_lambda, start, n_steps, times):
    """Spike times start + cumulative geometric gaps, written into `times` (-1 unused).

    Neuron a owns exponentials[offsets[a]:offsets[a + 1]] and the same slots of `times`.
    Returns each neuron's last time reached (one below n_steps means the neuron used up
    its draws before the window ended) and how many neurons did.
    """
    last = start.copy()
    n_short = 0
    for a in range(offsets.size - 1):
        t = start[a]
        c = offsets[a]
        while c < offsets[a + 1]:
            t += int(math.floor(exponentials[c] * inv_lambda[a])) + 1
            if t >= n_steps:
                break
            times[c] = t
            c += 1
        times[c:offsets[a + 1]] = -1
        last[a] = t
        n_short += t < n_steps
    return last, n_short


@njit(cache=True)
def _csr_by_step(times, offsets, owners, n_steps, more_times, more_offsets, more_of):
    """Counting sort of the valid (>= 0) times, neuron by neuron, into CSR by step.

    Neuron a's times are its block of `times`, then, if more_of[a] = k >= 0, block k of
    `more_times` (the draws it needed beyond its first block).
    """
    ptr = np.zeros(n_steps + 1, dtype=np.int64)
    for t in times:
        if t >= 0:
            ptr[t + 1] += 1
    for t in more_times:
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
        k = more_of[a]
        if k >= 0:
            for c in range(more_offsets[k], more_offsets[k + 1]):
                t = more_times[c]
                if t >= 0:
                    out[fill[t]] = owners[a]
                    fill[t] += 1
    return ptr, out


class _Plan:
    """What a window of given rates needs before any draw (cached: rates repeat)."""

    def __init__(self, p, n_steps):
        self.active = np.flatnonzero(p > 0)
        with np.errstate(divide='ignore'):
            self.inv_lambda = -1.0 / np.log1p(-p[self.active])    # 0 at p = 1: every step
        expected = n_steps * p[self.active]
        self.sizes = np.maximum(np.ceil(expected + SIGMAS_OF_MARGIN * np.sqrt(expected) + 4),
                                1).astype(np.int64)
        self.offsets = np.r_[0, np.cumsum(self.sizes)]
        # -1 per neuron: no time reached yet, no extra block; shared by every window of
        # this plan, so never written to.
        self.no_time = np.full(self.active.size, -1, dtype=np.int64)


@functools.lru_cache(maxsize=256)
def _plan(rates_bytes, n_steps, dt_ms, margin):
    rates_hz = np.frombuffer(rates_bytes, dtype=np.float64)
    p = rates_hz * dt_ms / 1000.0
    if np.any(~np.isfinite(p)) or np.any(p < 0) or np.any(p > 1):
        raise ValueError(f'rates_hz must be finite, >= 0 and at most 1/dt '
                         f'({1000.0 / dt_ms:g} Hz), got {rates_hz}')
    return _Plan(p, n_steps)


_NO_TIMES = np.empty(0, dtype=np.int64)      # no neuron needed more draws
_NO_BLOCKS = np.zeros(1, dtype=np.int64)


def poisson_spikes(rates_hz, n_steps, dt_ms, rng):
    """CSR spike train (ptr, neurons) of independent Bernoulli(rate * dt) neurons."""
    rates_hz = np.ascontiguousarray(rates_hz, dtype=np.float64)
    plan = _plan(rates_hz.tobytes(), int(n_steps), float(dt_ms), SIGMAS_OF_MARGIN)
    if plan.active.size == 0:
        return np.zeros(n_steps + 1, dtype=np.int64), np.empty(0, dtype=np.int64)
    times = np.empty(plan.offsets[-1], dtype=np.int64)
    last, n_short = _spike_times_from_gaps(rng.standard_exponential(plan.offsets[-1]),
                                           plan.offsets, plan.inv_lambda, plan.no_time,
                                           n_steps, times)
    if n_short == 0:
        return _csr_by_step(times, plan.offsets, plan.active, n_steps, _NO_TIMES, _NO_BLOCKS,
                            plan.no_time)
    # A few neurons outran their block: one more each, that cannot run out.
    pending = np.flatnonzero(last < n_steps)
    more_offsets = np.arange(pending.size + 1, dtype=np.int64) * n_steps
    more = np.empty(pending.size * n_steps, dtype=np.int64)
    _spike_times_from_gaps(rng.standard_exponential(more.size), more_offsets,
                           plan.inv_lambda[pending], last[pending], n_steps, more)
    more_of = plan.no_time.copy()
    more_of[pending] = np.arange(pending.size)
    return _csr_by_step(times, plan.offsets, plan.active, n_steps, more, more_offsets, more_of)
