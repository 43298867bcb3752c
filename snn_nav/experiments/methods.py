"""The methods a session can run: 'Q' (the Q-learning baseline) and the SNN presets:
the paper's S1-S4 and the extended S3x, S4x (model.md section 10).

The one place that knows both kinds of learner, so that the SNN's config
(`snn.config`) need not know Q-learning's, whose own config imports the SNN's
RewardConfig: neither imports the other. Cheap to import (the CLI's choices come from
here): Q-learning's module, which loads numpy, the world and the SNN agent, is imported
only when its config is asked for.
"""
from snn_nav.snn.config import SNN_METHODS, merge, one_of, snn_config

METHODS = ('Q',) + SNN_METHODS


def method_family(method):
    """'qlearning' or 'snn': which of a scenario's trial counts a method plays."""
    one_of(method, METHODS, 'method')
    return 'qlearning' if method == 'Q' else 'snn'


def method_config(method, overrides=None):
    """The config of `method` (METHODS) with optional overrides applied: a
    `qlearning.QLearningConfig` for 'Q', the preset's `SNNConfig` for an SNN."""
    one_of(method, METHODS, 'method')
    if method == 'Q':
        from snn_nav.experiments.qlearning import QLearningConfig
        return merge(QLearningConfig(), overrides, 'Q')
    return snn_config(method, overrides)
