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

All of that is opt-in: a ROS user does not expect a node to change its own scheduling,
so a node leaves every thread as the process started it ('inherit', its parameter
`thread_scheduling`'s default) unless asked for 'loop_roles' (the launcher's
--thread-scheduling loop_roles, which `snn-nav bench --ros` uses). Fast DDS starts its
threads in rclpy.init and in the node's construction, before the parameter can be
read, so the node notes its threads before rclpy.init and, once constructed, sets
those it has started since, one by one (Linux thread ids); a thread started later
inherits its creator's policy.
"""
import contextlib
import os
import threading
from enum import Enum

INHERIT = 'inherit'
LOOP_ROLES = 'loop_roles'
THREAD_SCHEDULINGS = (INHERIT, LOOP_ROLES)


class Role(Enum):
    """A node's place in the lockstep loop, which decides how its threads are scheduled."""
    LOOP = 'loop'              # on the hand-off, and so is its middleware (the controller),
                               # unless it is alone on one CPU: then like a STEPPER
    STEPPER = 'stepper'        # on the hand-off; its middleware threads are not (the sim)
    SIDE = 'side'              # beside it (reward node, conductor, recorder)


def thread_ids():
    """The ids of this process's threads."""
    return {int(thread) for thread in os.listdir('/proc/self/task')}


def check_thread_scheduling(thread_scheduling):
    """`thread_scheduling` if it is one of THREAD_SCHEDULINGS, else a ValueError naming it."""
    if thread_scheduling not in THREAD_SCHEDULINGS:
        raise ValueError(f'parameter thread_scheduling must be one of {THREAD_SCHEDULINGS}, '
                         f'got {thread_scheduling!r}')
    return thread_scheduling


def schedule_threads(thread_scheduling, role, started):
    """Schedule a node of `role` as its `thread_scheduling` parameter asks, from its
    executor thread once it is constructed; `started`: the ids of the threads it started
    (its middleware's). 'inherit' changes nothing; 'loop_roles' runs those SCHED_BATCH,
    and the executor thread too for a SIDE node, unless the middleware of a LOOP node
    has another CPU to run on or the process is not under normal scheduling.
    """
    check_thread_scheduling(thread_scheduling)
    middleware_beside = role is Role.LOOP and len(os.sched_getaffinity(0)) > 1
    if thread_scheduling == INHERIT or middleware_beside \
            or os.sched_getscheduler(0) != os.SCHED_OTHER:
        return
    batch = set(started) | ({threading.get_native_id()} if role is Role.SIDE else set())
    for thread in sorted(batch):
        with contextlib.suppress(ProcessLookupError):        # it has ended meanwhile
            os.sched_setscheduler(thread, os.SCHED_BATCH, os.sched_param(0))
