"""Poisson input spikes: Bernoulli(rate * dt) per step, drawn as geometric gaps."""
import numpy as np
import pytest

from snn_nav.snn import poisson
from snn_nav.snn.poisson import poisson_spikes

N_STEPS = 200


def counts_and_first_steps(rates_hz, repeats, rng):
    counts = np.zeros(len(rates_hz))
    first_at_zero = np.zeros(len(rates_hz))
    for _ in range(repeats):
        ptr, neurons = poisson_spikes(rates_hz, N_STEPS, 1.0, rng)
        counts += np.bincount(neurons, minlength=len(rates_hz))
        first_at_zero[neurons[ptr[0]:ptr[1]]] += 1
        steps = np.repeat(np.arange(N_STEPS), np.diff(ptr))
        assert np.all((np.diff(neurons) > 0) | (np.diff(steps) > 0))  # ascending within a step
    return counts / repeats, first_at_zero / repeats


@pytest.mark.parametrize('margin', [poisson.SIGMAS_OF_MARGIN, -10.0])
def test_counts_and_first_step_are_bernoulli(monkeypatch, margin):
    """Mean count n p and P(spike at step 0) = p; margin -10 forces the second draw."""
    monkeypatch.setattr(poisson, 'SIGMAS_OF_MARGIN', margin)
    rates_hz = np.array([0.0, 20.0, 50.0, 100.0])
    p = rates_hz / 1000.0
    repeats = 800
    mean_counts, first = counts_and_first_steps(rates_hz, repeats, np.random.default_rng(1))
    sd_counts = np.sqrt(N_STEPS * p * (1 - p) / repeats)
    assert np.all(np.abs(mean_counts - N_STEPS * p) <= 5 * sd_counts + 1e-12)
    sd_first = np.sqrt(p * (1 - p) / repeats)
    assert np.all(np.abs(first - p) <= 5 * sd_first + 1e-12)
    assert mean_counts[0] == 0.0


def test_full_rate_fires_every_step_and_bad_rates_are_named():
    ptr, neurons = poisson_spikes([1000.0, 0.0], 5, 1.0, np.random.default_rng(0))
    assert np.diff(ptr).tolist() == [1] * 5 and neurons.tolist() == [0] * 5
    with pytest.raises(ValueError, match='rates_hz'):
        poisson_spikes([2000.0], 5, 1.0, np.random.default_rng(0))
    with pytest.raises(ValueError, match='rates_hz'):
        poisson_spikes([-1.0], 5, 1.0, np.random.default_rng(0))


def test_same_generator_state_same_spikes():
    a = poisson_spikes(np.full(30, 60.0), N_STEPS, 1.0, np.random.default_rng(8))
    b = poisson_spikes(np.full(30, 60.0), N_STEPS, 1.0, np.random.default_rng(8))
    assert all(np.array_equal(x, y) for x, y in zip(a, b))


def test_slots_a_neuron_did_not_use_read_minus_one_whatever_they_held():
    """The times buffer is not cleared before a window: the draws mark what they leave."""
    offsets = np.array([0, 6, 12])
    exponentials = np.full(12, 0.5)
    inv_lambda = np.array([20.0, 2.0])        # gaps 11 and 2 steps
    times = np.full(12, 777, dtype=np.int64)
    last, n_short = poisson._spike_times_from_gaps(exponentials, offsets, inv_lambda,
                                                   np.full(2, -1), 30, times)
    assert times.tolist() == [10, 21, -1, -1, -1, -1, 1, 3, 5, 7, 9, 11]
    assert last.tolist() == [32, 11] and n_short == 1     # neuron 1 ran out of draws
