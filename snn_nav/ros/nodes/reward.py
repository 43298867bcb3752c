"""reward_node: model.md section 5 rewards routed per section 6, one /reward message per step.

For each step (the three sensor messages and /trial/outcome, matched by stamp; copies
republished for late joiners are ignored) it publishes the 12 group rewards of
`rewards.group_rewards`, the same call the in-process experiment makes, as a
Float64MultiArray whose dim[i].label names data[i] (rewards.GROUP_NAMES). One message
per stamp, in stamp order: the controller matches the n-th reward to the n-th step.
The step topics come in raw (serialized CDR, read by `messages.*_from_cdr`).
"""
import sys
import time

from std_msgs.msg import Float64MultiArray

from snn_nav.ros.nodes.qos import REWARD_WRITER_QOS, STREAM_QOS, subscribe_steps
from snn_nav.ros.nodes.runtime import BaseNode, Param, main as run_node
from snn_nav.ros.scheduling import Role
from snn_nav.snn import config
from snn_nav.snn.rewards import group_rewards
from snn_nav.wire import messages as m


class RewardNode(BaseNode):
    """Per-step rewards of every synapse group of an SNN method."""
    EXECUTABLE = 'reward_node'
    ROLE = Role.SIDE            # pipelined: a step's reward is due after its command
    PARAMETERS = (
        Param('method', 'S4', 'SNN preset whose reward settings apply: '
              + ' | '.join(config.SNN_METHODS)),
        Param('config', '', 'YAML of overrides of the preset (empty: none)'),
        Param('added_latency_s', 0.0, 'wait this long before each reward (fault injection: '
              'lockstep must not depend on timing)'),
    )

    def __init__(self):
        super().__init__('reward')
        p = self.params
        if p['method'] not in config.SNN_METHODS:
            raise ValueError(f'parameter method must be one of {config.SNN_METHODS}, '
                             f'got {p["method"]!r}')
        overrides = config.load_overrides(p['config']) if p['config'] else None
        self.cfg = config.snn_config(p['method'], overrides)
        subscribe_steps(self, m.STEP_PARTS, self.publish_reward, lambda part: STREAM_QOS)
        self.pub = self.create_publisher(Float64MultiArray, m.REWARD, REWARD_WRITER_QOS)

    def publish_reward(self, stamp_ns, parts):
        obs, event = m.step_from_parts(parts)
        if self.params['added_latency_s'] > 0:
            time.sleep(self.params['added_latency_s'])
        self.pub.publish(m.reward_cdr(group_rewards(obs, event.outcome, self.cfg)))


def main(argv=None):
    return run_node(RewardNode, argv)


if __name__ == '__main__':
    sys.exit(main())
