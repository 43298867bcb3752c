"""Which messages belong to the same control step (no ROS here).

Over ROS one step k is spread over several topics: the sensor messages and the trial
event (stamped with step k's sim time) and, for the SNN, the reward (a
Float64MultiArray, which has no stamp). Lockstep exactness rests on two rules:
- stamped parts are matched by stamp; a stamp is delivered once, so the copies the
  simulator republishes for late joiners are dropped;
- unstamped parts are matched by sequence: their publisher sends exactly one per
  stamp, in stamp order, on a reliable keep-all topic, so the n-th one belongs to the
  n-th delivered stamp.
Per topic, DDS reliable delivery keeps order, so steps complete in stamp order.
StepAssembler matches the stamped parts; RewardPipeline pairs the SNN's steps with
its rewards.

A stranger's messages on the step topics (garbage, or stamps of no real step) never
hold the real steps back: only a complete step (every stamped part at one stamp)
moves the last delivered stamp on, so a part alone never does; a part stamped more
than MAX_LEAD_NS ahead of the last delivered step is refused, so a forged step far
ahead cannot make the real ones look delivered; and at most MAX_PENDING incomplete
stamps are kept (the farthest ahead go first), so a flood of them costs no memory.
"""
from collections import deque

# A real stack's next step is a period or a few lost ones ahead; an hour of stamps is not.
MAX_LEAD_NS = 3600 * 10 ** 9
MAX_PENDING = 64        # incomplete steps held (a real stack has one or two at a time)


class StepAssembler:
    """Collects the parts of each step; `add` returns the steps it completed, in order.

    stamped: names of the parts that carry the step's stamp (ns).
    A delivered step is (stamp_ns, {part: value}). A part stamped more than
    max_lead_ns after the last delivered step is a ValueError.
    """

    def __init__(self, stamped, max_lead_ns=MAX_LEAD_NS):
        self.stamped = tuple(stamped)
        if not self.stamped:
            raise ValueError('a step needs at least one stamped part')
        self.max_lead_ns = max_lead_ns
        self.last_stamp_ns = None
        self._pending = {}

    def add(self, part, value, stamp_ns=None):
        if part not in self.stamped:
            raise ValueError(f'unknown part {part!r}; parts: {self.stamped}')
        if stamp_ns is None:
            raise ValueError(f'part {part!r} is stamped: give its stamp_ns')
        if self.last_stamp_ns is not None:
            if stamp_ns <= self.last_stamp_ns:
                return []                   # delivered (or passed over) already
            if stamp_ns - self.last_stamp_ns > self.max_lead_ns:
                raise ValueError(f'stamp {stamp_ns} ns is more than {self.max_lead_ns} ns '
                                 f'after the last step\'s, {self.last_stamp_ns} ns')
        parts = self._pending.setdefault(stamp_ns, {})
        parts.setdefault(part, value)
        if len(parts) < len(self.stamped):
            if len(self._pending) > MAX_PENDING:
                del self._pending[max(self._pending)]
            return []
        # Only this stamp can have just completed; the older ones still pending never will.
        del self._pending[stamp_ns]
        if self._pending:
            self._pending = {s: p for s, p in self._pending.items() if s > stamp_ns}
        self.last_stamp_ns = stamp_ns
        return [(stamp_ns, parts)]


class RewardPipeline:
    """The SNN controller's order of work over its delivered steps and its rewards.

    The n-th reward is the n-th delivered step's. A running step is acted on at once
    (its window does not depend on its reward) and its reward learned before the next
    step is handled; a step that ends the trial waits for its reward, which closes it.
    Until a first reward has come, nothing is acted on: that reward proves the reward
    node is up and receives every later step, so none is answered behind its back.
    `add_step` and `add_reward` return the work now due, in order: ('act', step),
    ('learn', reward) or ('close', step, reward).
    """

    def __init__(self):
        self._steps = deque()            # (step, running) not yet handled
        self._rewards = deque()          # rewards not yet paired with their step
        self._awaiting_reward = False    # the last step acted; its reward is to come
        self._reward_node_up = False     # a reward has come

    def add_step(self, step, running):
        self._steps.append((step, bool(running)))
        return self._due()

    def add_reward(self, reward):
        self._rewards.append(reward)
        self._reward_node_up = True
        return self._due()

    def _due(self):
        due = []
        while True:
            if self._awaiting_reward:
                if not self._rewards:
                    return due
                due.append(('learn', self._rewards.popleft()))
                self._awaiting_reward = False
            elif not self._steps or not self._reward_node_up:
                return due
            elif self._steps[0][1]:
                due.append(('act', self._steps.popleft()[0]))
                self._awaiting_reward = True
            elif self._rewards:
                due.append(('close', self._steps.popleft()[0], self._rewards.popleft()))
            else:
                return due
