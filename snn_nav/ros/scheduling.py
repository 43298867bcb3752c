"""Which threads may preempt the loop's step under normal scheduling: none but the loop's.

A control step is a hand-off between two executor threads: the sim's (the command
in, the world's step, the step's messages out) and the controller's (the messages
in, the window, the command out). Under normal scheduling (CFS / EEVDF) a thread
woken on a busy core preempts the one running there, and many wake during a step:
the reward node, the conductor and the recorder on each step message, and the sim's
own Fast DDS threads (its event thread on each burst of publishes, its receive
threads on the readers' acknowledgements). Each preemption stretches the sim's step
by a context switch or two. SCHED_BATCH threads never preempt on wakeup and keep
their full share of the CPU, so:
- a side node (not on the hand-off) runs SCHED_BATCH, every thread of it;
- the sim's middleware threads run SCHED_BATCH, its executor thread normally.
The controller's middleware threads deliver what its executor waits for: on another
CPU they do so while it computes, so they stay as they are, unless the controller has
one CPU to itself (the launcher's --controller-cpu): there they could only cut into
its window, and they run SCHED_BATCH too. Under SCHED_FIFO (--realtime-priority)
threads of one priority do not preempt each other anyway, and nothing here changes.
"""
import contextlib
import os
from enum import Enum


class Role(Enum):
    """A node's place in the lockstep loop, which decides how its threads are scheduled."""
    LOOP = 'loop'              # on the hand-off, and so is its middleware (the controller),
                               # unless it is alone on one CPU: then like a STEPPER
    STEPPER = 'stepper'        # on the hand-off; its middleware threads are not (the sim)
    SIDE = 'side'              # beside it (reward node, conductor, recorder)


@contextlib.contextmanager
def scheduled_as(role):
    """Start the node of `role` in this block (rclpy.init and the node's construction,
    where Fast DDS starts its threads, which inherit their creator's policy)."""
    middleware_beside = role is Role.LOOP and len(os.sched_getaffinity(0)) > 1
    if middleware_beside or os.sched_getscheduler(0) != os.SCHED_OTHER:
        yield
        return
    os.sched_setscheduler(0, os.SCHED_BATCH, os.sched_param(0))
    try:
        yield
    finally:
        if role is not Role.SIDE:       # the executor thread itself is back to normal
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
