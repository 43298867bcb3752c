"""qlearning_node: the tabular Q-learning baseline on the same topics as the SNN.

The same loop as snn_controller_node (one /cmd_vel per running stamp, learning per
trial, checkpoints); its reward is its own scalar (model.md section 8, `qlearning.q_reward`),
computed here from the step's observation and outcome, so it needs no /reward.
"""
import sys

from snn_nav.ros.nodes.controller import COMMON_PARAMETERS, AgentNode
from snn_nav.ros.nodes.runtime import main as run_node


class QLearningNode(AgentNode):
    """The Q-learning baseline: sensors in, /cmd_vel out (forward, left or right 30 deg)."""
    EXECUTABLE = 'qlearning_node'
    PARAMETERS = COMMON_PARAMETERS
    METHOD = 'Q'

    def __init__(self):
        super().__init__('qlearning')

    def reward(self, obs, outcome, parts):
        return self.reward_of(obs, outcome)


def main(argv=None):
    return run_node(QLearningNode, argv)


if __name__ == '__main__':
    sys.exit(main())
