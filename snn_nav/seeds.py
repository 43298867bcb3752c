"""One integer seed per session, split into independent streams (model.md section 9).

Each consumer owns its stream (the world, the network, the policy), so one process
and the ROS stack, where each node builds only its own, draw the same numbers.
"""
import json
from dataclasses import dataclass

import numpy as np

STREAMS = ('world', 'network', 'policy')


@dataclass(frozen=True)
class SessionStreams:
    world: np.random.Generator
    network: np.random.Generator
    policy: np.random.Generator


def session_streams(seed):
    """The three generators of session `seed`, always spawned in the order of STREAMS."""
    children = np.random.SeedSequence(int(seed)).spawn(len(STREAMS))
    return SessionStreams(*(np.random.default_rng(child) for child in children))


def room_world_streams(seed, rooms):
    """One world stream per room of a session of `rooms` rooms. Room 0's is the session's
    'world' stream, so a one-room session draws what it always did; room k's is the seed's
    child len(STREAMS) + k - 1, spawned after the three of STREAMS."""
    children = np.random.SeedSequence(int(seed)).spawn(len(STREAMS) + rooms - 1)
    return [np.random.default_rng(child) for child in children[:1] + children[len(STREAMS):]]


def stream(seed, name):
    """Only the generator `name` of session `seed` (what a single node needs)."""
    return getattr(session_streams(seed), name)


def rng_state_json(rng):
    """A generator's full state as JSON text (what a checkpoint stores, no pickle)."""
    return json.dumps(rng.bit_generator.state)


def rng_from_state_json(text):
    """The generator `rng_state_json` described, continuing exactly where it stopped."""
    state = json.loads(text)
    bit_generator = getattr(np.random, state['bit_generator'])()
    bit_generator.state = state
    return np.random.Generator(bit_generator)
