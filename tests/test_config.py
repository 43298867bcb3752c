"""The typed config: presets S1-S4 (Table II), overrides, YAML round trip, clear errors."""
import pytest

from snn_nav.experiments.methods import method_config
from snn_nav.snn.config import ConfigError, SNNConfig, from_yaml, load_overrides, snn_config, \
    to_yaml


@pytest.mark.parametrize('method, hidden, table, rule, k', [
    ('S1', 'reference', 'reference', 'additive', 0.3),
    ('S2', 'reference', 'reference', 'multiplicative', 1.3),
    ('S3', 'proposed', 'proposed', 'additive', 0.3),
    ('S4', 'proposed', 'proposed', 'multiplicative', 1.3),
])
def test_presets_are_table_two(method, hidden, table, rule, k):
    cfg = snn_config(method)
    assert isinstance(cfg, SNNConfig) and cfg.method == method
    assert (cfg.network.hidden, cfg.network.frequency_table) == (hidden, table)
    assert (cfg.plasticity.rule, cfg.reward.k) == (rule, k)
    expected_gamma = cfg.plasticity.gamma_additive if rule == 'additive' else \
        cfg.plasticity.gamma_multiplicative
    assert cfg.plasticity.gamma == expected_gamma


EXTENSIONS = {'network.ultrasonic_code': ('clearance', 'proximity'),
              'network.target_code': ('region_rate', 'bearing_pair'),
              'network.front_code': ('one_group', 'sided'),
              'network.target_near_obstacle': ('fire', 'silent'),
              'network.initial_weights': ('independent', 'mirrored'),
              'reward.side_rule': ('nearest_reading', 'nearest_interval'),
              'reward.target_reward': ('one_sided', 'push_pull'),
              'reward.target_reward_range': ('within_d_tar', 'everywhere'),
              'plasticity.reward_baseline_tau_steps': (0.0, 300.0)}
# S4r's departures for rooms with structure, on top of those (paper, S3x and S4x, S4r): three
# move a goal-seeking field on, one is new.
STRUCTURED = {'network.ultrasonic_code': ('clearance', 'proximity', 'graded'),
              'network.target_near_obstacle': ('fire', 'silent', 'fade_beyond_target'),
              'reward.side_rule': ('nearest_reading', 'nearest_interval', 'nearest_reading'),
              'plasticity.normalization': ('none', 'none', 'incoming_sum')}
PATHS = {**EXTENSIONS, **STRUCTURED}


def field(cfg, path):
    section, name = path.split('.')
    return getattr(getattr(cfg, section), name)


@pytest.mark.parametrize('method', ['S1', 'S2', 'S3', 'S4'])
def test_the_papers_presets_keep_the_papers_model_in_every_extension_field(method):
    cfg = snn_config(method)
    assert {path: field(cfg, path) for path in PATHS} == \
        {path: values[0] for path, values in PATHS.items()}


@pytest.mark.parametrize('method, base', [('S3x', 'S3'), ('S4x', 'S4')])
def test_an_extended_preset_is_its_paper_preset_with_the_goal_seeking_fields(method, base):
    cfg, paper = snn_config(method), snn_config(base)
    assert cfg.method == method
    assert {path: field(cfg, path) for path in EXTENSIONS} == \
        {path: values[1] for path, values in EXTENSIONS.items()}
    rest = {path: values[0] for path, values in EXTENSIONS.items()}
    assert snn_config(method, rest) == snn_config(base, {'method': method})
    assert paper.neuron == cfg.neuron and paper.plasticity.rule == cfg.plasticity.rule


def test_s4r_is_s4x_with_the_departures_for_rooms_with_structure():
    s4x, s4r = snn_config('S4x'), snn_config('S4r')
    assert {path: field(s4x, path) for path in PATHS} == \
        {**{path: values[1] for path, values in EXTENSIONS.items()},
         **{path: values[1] for path, values in STRUCTURED.items()}}
    assert {path: field(s4r, path) for path in PATHS} == \
        {**{path: values[1] for path, values in EXTENSIONS.items()},
         **{path: values[2] for path, values in STRUCTURED.items()}}
    back = {path: values[1] for path, values in STRUCTURED.items()}
    assert snn_config('S4r', back) == snn_config('S4x', {'method': 'S4r'})
    paper = {path: values[0] for path, values in PATHS.items()}
    assert snn_config('S4r', paper) == snn_config('S4', {'method': 'S4r'})
    assert snn_config('S4').neuron == s4r.neuron and s4r.plasticity.rule == 'multiplicative'


def test_nested_and_dotted_overrides_and_yaml_round_trip(tmp_path):
    cfg = snn_config('S4', {'neuron': {'tau_m_ms': 10}, 'simulation.window_ms': 250})
    assert cfg.neuron.tau_m_ms == 10.0 and isinstance(cfg.neuron.tau_m_ms, float)
    assert cfg.simulation.steps_per_window == 250
    assert from_yaml(to_yaml(cfg)) == cfg
    path = tmp_path / 'over.yaml'
    path.write_text('plasticity:\n  gamma_multiplicative: 3.0e-5\nreward.routing: global\n')
    over = snn_config('S4', load_overrides(path))
    assert over.plasticity.gamma_multiplicative == 3e-5 and over.reward.routing == 'global'


@pytest.mark.parametrize('overrides, message', [
    ({'plasticity.gama': 1.0}, r"S4.plasticity: unknown key 'gama'"),
    ({'plasticity.rule': 'hebbian'}, 'PlasticityConfig.rule: must be one of'),
    ({'neuron': {'tau_m_ms': 'fast'}}, r'S4.neuron.tau_m_ms: expected float'),
    ({'simulation.window_ms': 10.5}, 'whole number of dt_ms'),
    ({'neuron.v_th_mv': -70.0}, 'v_th_mv'),
    ({'neuron': 3}, 'S4.neuron: expected a mapping'),
    ({'neuron.tau_m_ms.fast': 3}, 'S4.neuron.tau_m_ms: is a value, not a section'),
    ({'network.target_code': 'compass'}, 'NetworkConfig.target_code: must be one of'),
    ({'reward.side_rule': 'left'}, 'RewardConfig.side_rule: must be one of'),
    ({'plasticity.reward_baseline_tau_steps': 0.5}, 'must be 0 \\(off\\) or >= 1'),
])
def test_bad_overrides_are_named(overrides, message):
    with pytest.raises(ConfigError, match=message):
        snn_config('S4', overrides)


def test_unknown_method_and_unreadable_file_are_named(tmp_path):
    with pytest.raises(ConfigError, match="method: must be one of .*, got 'S5'"):
        method_config('S5')
    with pytest.raises(ConfigError, match="method: must be one of .*'S4r'\\), got 'Q'"):
        snn_config('Q')          # an SNN preset only
    bad = tmp_path / 'bad.yaml'
    bad.write_text('- a list\n')
    with pytest.raises(ConfigError, match='bad.yaml'):
        load_overrides(bad)
    with pytest.raises(ConfigError, match='missing.yaml'):
        load_overrides(tmp_path / 'missing.yaml')


def test_q_learning_config_comes_from_the_same_entry_point():
    cfg = method_config('Q', {'alpha': 0.2})
    assert type(cfg).__name__ == 'QLearningConfig' and cfg.alpha == 0.2
