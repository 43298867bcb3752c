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
"""
from collections import deque


class StepAssembler:
    """Collects the parts of each step; `add` returns the steps it completed, in order.

    stamped: names of the parts that carry the step's stamp (ns).
    sequenced: names of the parts matched by order, one per delivered stamp.
    A delivered step is (stamp_ns, {part: value}).
    """

    def __init__(self, stamped, sequenced=()):
        self.stamped = tuple(stamped)
        self.sequenced = tuple(sequenced)
        if not self.stamped:
            raise ValueError('a step needs at least one stamped part')
        self.last_stamp_ns = None
        self._pending = {}
        self._queues = {name: deque() for name in self.sequenced}

    def add(self, part, value, stamp_ns=None):
        if part in self._queues:
            self._queues[part].append(value)
        elif part in self.stamped:
            if stamp_ns is None:
                raise ValueError(f'part {part!r} is stamped: give its stamp_ns')
            if self.last_stamp_ns is None or stamp_ns > self.last_stamp_ns:
                self._pending.setdefault(stamp_ns, {}).setdefault(part, value)
        else:
            raise ValueError(f'unknown part {part!r}; parts: {self.stamped + self.sequenced}')
        return self._complete()

    def _complete(self):
        delivered = []
        while True:
            ready = [stamp for stamp, parts in self._pending.items()
                     if len(parts) == len(self.stamped)]
            if not ready or not all(self._queues.values()):
                return delivered
            stamp_ns = min(ready)
            parts = self._pending.pop(stamp_ns)
            parts.update((name, queue.popleft()) for name, queue in self._queues.items())
            self._pending = {s: p for s, p in self._pending.items() if s > stamp_ns}
            self.last_stamp_ns = stamp_ns
            delivered.append((stamp_ns, parts))
