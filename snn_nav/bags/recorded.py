"""A run as its bag recorded it: the scenario, the steps matched by stamp, the trials' states.

Shared by analysis (trials, SR, N_mv) and the animation of a bag. A bag is read as its
session's nodes name their topics (`read_session`): relative to the namespace the
session ran in, so a bag recorded under `--namespace NS` (/NS/odom, ...) reads as one
recorded in the root namespace (/odom, ...). A step's messages are matched by stamp
with the nodes' own readers (`messages.StepReader`), so the copies the sim republishes
while it waits for a command count once.
"""
import dataclasses
import tempfile
from importlib import resources
from pathlib import Path

import numpy as np

from sim_node.scenario import load_scenario, shipped_scenarios
from snn_nav.bags.reader import read_bag
from snn_nav.wire import messages as m

NS_PER_S = 1e9


class AnalysisError(ValueError):
    """The bag lacks what an analysis needs; the message says what and why."""


class _InAnyNamespace:
    """A read_bag topic filter: the topics of relative `names`, in whatever namespace."""

    def __init__(self, names):
        self.endings = tuple('/' + name for name in names)

    def __contains__(self, topic):
        return topic.endswith(self.endings)


def session_namespace(bag):
    """The namespace of the session a bag recorded ('' for the root): where its sim
    latched scenario/map. A bag recorded in the root namespace can hold other
    sessions' topics too (its recorder records every namespace below its own)."""
    ending = '/' + m.SCENARIO_MAP
    found = sorted(topic[:-len(ending)] for topic in bag.topics if topic.endswith(ending))
    if not found or found[0] == '' or len(found) == 1:
        return found[0] if found else ''
    raise AnalysisError(f'bag {bag.path} holds the sessions of namespaces '
                        f'{", ".join(found)}: record one session per bag (a session\'s '
                        'recorder records its own namespace)')


def read_session(path, names=None):
    """The bag at `path` with the topics of its session's namespace, named relative to
    it as the nodes name them (messages.ODOM, ...); only `names` (relative) if given.
    BagReadError or AnalysisError say what is wrong with it."""
    bag = read_bag(path, None if names is None else _InAnyNamespace(names))
    under = session_namespace(bag) + '/'
    relative = {topic: topic[len(under):] for topic in bag.topics if topic.startswith(under)}
    return dataclasses.replace(
        bag, topics={relative[topic]: kind for topic, kind in bag.topics.items()
                     if topic in relative},
        metadata={relative[topic]: data for topic, data in bag.metadata.items()
                  if topic in relative},
        messages=[dataclasses.replace(message, topic=relative[message.topic])
                  for message in bag.messages if message.topic in relative])


def scenario_from_map(text):
    """The Scenario of a scenario YAML text; a shipped one keeps its number."""
    for name in shipped_scenarios():
        if (resources.files('sim_node') / 'scenarios' / f'{name}.yaml').read_text() == text:
            return load_scenario(name)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / 'recorded_scenario.yaml'
        path.write_text(text)
        return load_scenario(str(path))


def recorded_scenario(bag):
    """The Scenario whose YAML the sim latched on /scenario/map."""
    maps = bag.of(m.SCENARIO_MAP)
    if not maps:
        raise AnalysisError(f'bag {bag.path} has no {m.topic_text(m.SCENARIO_MAP)} message '
                            '(the sim latches it: was the recorder subscribed to every topic?)')
    return scenario_from_map(m.text_from_cdr(maps[-1].data, m.SCENARIO_MAP))


def matched_steps(bag, step_parts):
    """[(stamp_ns, {part name: read value})] of every step the bag holds all `step_parts`
    (messages.StepPart) of, once each (the sim's republished copies dropped)."""
    reader = m.StepReader(step_parts)
    parts_of_topics = {step_part.topic: step_part for step_part in step_parts}
    steps = []
    for message in bag.messages:
        step_part = parts_of_topics.get(message.topic)
        if step_part is not None:
            steps += reader.add(step_part, message.data)
    return steps


def control_period_s(stamps_ns):
    """The sim time of one step: consecutive steps are stamped one period apart."""
    gaps = np.diff(np.array(stamps_ns, dtype=np.int64))
    return float(gaps[gaps > 0].min()) / NS_PER_S if (gaps > 0).any() else None


def trial_states(bag):
    """{trial index: the conductor's state dict for it}, from /trial/state."""
    return {state['trial']: state for state in
            (m.trial_state_from_cdr(msg.data) for msg in bag.of(m.TRIAL_STATE))}
