"""Hand-made spike trains for the engine's tests."""
import numpy as np


def train(n_steps, events):
    """The CSR spike train (row pointers per step, neuron indices) of (step, neuron) events."""
    events = sorted(events)
    ptr = np.zeros(n_steps + 1, dtype=np.int64)
    for step, _ in events:
        ptr[step + 1] += 1
    return np.cumsum(ptr), np.array([neuron for _, neuron in events], dtype=np.int64)
