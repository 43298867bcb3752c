"""Every parameter of the SNN methods in one typed config (model.md sections 2-7), with YAML in and out.

A config is a tree of frozen dataclasses. The presets S1-S4 (the paper's Table II) are
data, `snn_nav/snn/presets/S*.yaml`, each a set of overrides of the defaults below; a user's
YAML (`snn-nav run --config`) overrides a preset the same way. Each open parameter
(a **Choice** of docs/model.md) carries its default and a one-line reason; the paper's fixed values
say where they come from. Departures from the paper (model.md section 10) are fields too,
each with a default that is the paper's model; only the extended presets S3x, S4x and S4r set
them.
"""
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

PRESETS_DIR = Path(__file__).parent / 'presets'
PAPER_METHODS = ('S1', 'S2', 'S3', 'S4')      # the paper's Table II
EXTENDED_METHODS = ('S3x', 'S4x', 'S4r')      # beyond the paper (model.md section 10)
SNN_METHODS = PAPER_METHODS + EXTENDED_METHODS  # the presets


class ConfigError(ValueError):
    """A config value or key that cannot be used; the message names it."""


def _require(condition, where, message):
    if not condition:
        raise ConfigError(f'{where}: {message}')


def one_of(value, choices, where):
    """A ConfigError at `where` unless `value` is one of `choices`."""
    _require(value in choices, where, f'must be one of {choices}, got {value!r}')


def _choices(obj, allowed):
    """A ConfigError naming the field unless each field of `allowed` holds one of its
    values ({field name: allowed values})."""
    for name, values in allowed.items():
        one_of(getattr(obj, name), values, f'{type(obj).__name__}.{name}')


def _positive(obj, names):
    for name in names:
        value = getattr(obj, name)
        _require(value > 0, f'{type(obj).__name__}.{name}', f'must be > 0, got {value}')


@dataclass(frozen=True)
class NetworkConfig:
    """Layers, Dale signs and weight bounds (model.md section 3, Table I)."""
    hidden: str = 'proposed'            # 'reference' (210 E) or 'proposed' (104 E + 104 I)
    frequency_table: str = 'proposed'   # model.md section 2 encoding table, 'reference' or 'proposed'
    n_input_e_per_group: int = 15       # paper V-A
    n_input_i_per_group: int = 15       # paper V-A
    w_max_mv: float = 5.0               # Table I: excitatory bound, |w| <= 5 mV
    w_min_mv: float = -5.0              # Table I: inhibitory bound
    reduced_bound_mv: float = 2.5       # Table I: the proposed network's other half
    # Which input-to-hidden synapses get reduced_bound_mv (model.md section 3 Choice): 'onto_hidden_I'
    # (default: the half onto hidden inhibitory neurons), 'onto_hidden_E', 'none'.
    reduced_bound_synapses: str = 'onto_hidden_I'
    # Extensions (model.md section 10.1); the defaults are the paper's encoding.
    # 'clearance': a beam fires faster the farther its echo (paper V-B); 'proximity': the
    # same three frequencies the other way round, so a beam with nothing near is silent
    # and cannot carry a bias every clear step would train; 'graded': proximity's rates
    # joined by a line (the top rate at contact, falling to 0 at the far interval's
    # start, 200 px), so the network sees how near, not only which interval
    # (model.md section 10.1).
    ultrasonic_code: str = 'clearance'
    # 'region_rate': one group, its rate set by the target's region (paper V-B);
    # 'bearing_pair': two groups, target on the right / on the left, each at the top
    # rate times min(|bearing|, 90 deg) / 90 deg on its side, silent on the other.
    target_code: str = 'region_rate'
    # 'one_group': the front beam is one group (paper V-B); 'sided': two, obstacle ahead
    # on the right / on the left as the sides' intervals tell (interval_side), the other
    # silent, so that each group's synapses get rewards of one sign (model.md section 10.1).
    front_code: str = 'one_group'
    # 'fire': the target's side groups fire whatever the beams read (paper V-B);
    # 'silent': they are silent while a beam reads in its nearest interval (0-99 px,
    # where r1 and r2 apply), so that an obstacle reflex is not summed with a target
    # reflex that undoes it; 'fade': their rates scaled by the nearest reading over
    # that interval's edge (100 px), at most 1, so that the target's pull weakens as an
    # obstacle nears instead of vanishing wherever anything is within 100 px, as it
    # always is among pillars; 'fade_beyond_target': fade's scale over the lesser of
    # 100 px and the target's distance, so that an obstacle farther than the target
    # (the wall behind a target in a corner) does not weaken its pull (model.md
    # section 10.1).
    target_near_obstacle: str = 'fire'
    # 'independent': every initial weight drawn on its own (Table I); 'mirrored': the
    # right half's weights those of the left half from the mirrored inputs, so the
    # untrained robot has no handedness to unlearn (model.md section 10.1).
    initial_weights: str = 'independent'

    def __post_init__(self):
        _choices(self, {'hidden': ('reference', 'proposed'),
                        'frequency_table': ('reference', 'proposed'),
                        'ultrasonic_code': ('clearance', 'proximity', 'graded'),
                        'target_code': ('region_rate', 'bearing_pair'),
                        'front_code': ('one_group', 'sided'),
                        'target_near_obstacle': ('fire', 'silent', 'fade',
                                                 'fade_beyond_target'),
                        'initial_weights': ('independent', 'mirrored'),
                        'reduced_bound_synapses': ('onto_hidden_I', 'onto_hidden_E', 'none')})
        _positive(self, ('n_input_e_per_group', 'n_input_i_per_group', 'w_max_mv',
                         'reduced_bound_mv'))
        _require(self.w_min_mv < 0, 'NetworkConfig.w_min_mv', f'must be < 0, got {self.w_min_mv}')


@dataclass(frozen=True)
class NeuronConfig:
    """Leaky integrate-and-fire parameters (eq. 1; all model.md section 3 Choices)."""
    tau_m_ms: float = 20.0       # the textbook cortical membrane time constant
    v_rest_mv: float = -65.0     # a typical resting potential
    v_th_mv: float = -50.0       # 15 mV above rest: three strong (5 mV) inputs fire a neuron
    v_reset_mv: float = -65.0    # reset to rest, the simplest LIF
    refractory_ms: float = 2.0   # caps rates at 333 Hz (dt 1 ms), far above the 0-100 Hz inputs

    def __post_init__(self):
        _positive(self, ('tau_m_ms',))
        _require(self.refractory_ms >= 0, 'NeuronConfig.refractory_ms',
                 f'must be >= 0, got {self.refractory_ms}')
        _require(self.v_th_mv > self.v_reset_mv and self.v_th_mv > self.v_rest_mv,
                 'NeuronConfig.v_th_mv', f'must exceed v_rest_mv and v_reset_mv, got '
                 f'{self.v_th_mv} (rest {self.v_rest_mv}, reset {self.v_reset_mv})')


@dataclass(frozen=True)
class SimulationConfig:
    """Time discretisation (model.md sections 3, 7 Choices)."""
    dt_ms: float = 1.0           # 1 ms resolves the 20 ms STDP window and 100 Hz inputs
    window_ms: float = 500.0     # SNN time per control step: enough spikes for a rate, fast

    def __post_init__(self):
        _positive(self, ('dt_ms', 'window_ms'))
        steps = self.window_ms / self.dt_ms
        _require(abs(steps - round(steps)) < 1e-9, 'SimulationConfig.window_ms',
                 f'must be a whole number of dt_ms ({self.dt_ms}), got {self.window_ms}')

    @property
    def steps_per_window(self):
        return int(round(self.window_ms / self.dt_ms))


@dataclass(frozen=True)
class PlasticityConfig:
    """Florian's traces and the two reward-modulated rules (model.md section 4, Table I)."""
    rule: str = 'multiplicative'       # 'additive' (A-RM-STDP, eq. 3) or 'multiplicative' (eq. 8)
    a_plus_mv: float = 1.0             # Table I
    a_minus_mv: float = -1.0           # Table I
    tau_plus_ms: float = 20.0          # Table I
    tau_minus_ms: float = 20.0         # Table I
    tau_z_ms: float = 25.0             # Florian's eligibility time constant (model.md section 4 Choice)
    # model.md section 4's 2e-5 moves the median weight 0.13% per |r| = 1 step here too (its
    # calibration), but drove one motor to its bound and the robot into endless circles.
    # Tuned (S4, seeds 1000-1003, scenarios 1-3, docs/results.md): 2e-6..4e-6 learn best.
    gamma_multiplicative: float = 3e-6
    # Tuned like gamma_M (S3, seeds 1000-1002, scenarios 1 and 3): 1.25e-5..2.5e-5 learn
    # best; 5e-5 (gamma_M x 2.5 mV at model.md section 4's starting gamma_M) sends the robot into circles.
    gamma_additive: float = 2.5e-5
    # Extension (model.md section 10.3): > 0 makes each step's reward r - r_bar, r_bar its
    # running mean over about this many control steps (reward prediction error); 0 is
    # the paper's rule, the reward as it is.
    reward_baseline_tau_steps: float = 0.0
    # Extension (model.md section 10.3): 'incoming_sum' scales, after every update, each
    # neuron's incoming magnitudes from excitatory and from inhibitory neurons, apart,
    # back to the sum they have on average at the start (half the sum of their bounds):
    # learning then moves drive between a neuron's inputs and cannot grow it; 'none' is
    # the paper's rule.
    normalization: str = 'none'

    def __post_init__(self):
        _choices(self, {'rule': ('additive', 'multiplicative'),
                        'normalization': ('none', 'incoming_sum')})
        _require(self.reward_baseline_tau_steps == 0 or self.reward_baseline_tau_steps >= 1,
                 'PlasticityConfig.reward_baseline_tau_steps',
                 f'must be 0 (off) or >= 1 control step, got {self.reward_baseline_tau_steps}')
        _positive(self, ('a_plus_mv', 'tau_plus_ms', 'tau_minus_ms', 'tau_z_ms'))
        _require(self.a_minus_mv < 0, 'PlasticityConfig.a_minus_mv',
                 f'must be < 0 (depression), got {self.a_minus_mv}')
        _require(self.gamma_multiplicative >= 0 and self.gamma_additive >= 0,
                 'PlasticityConfig.gamma_*', 'learning rates must be >= 0')

    @property
    def gamma(self):
        """The learning rate of the configured rule."""
        return self.gamma_multiplicative if self.rule == 'multiplicative' else self.gamma_additive


@dataclass(frozen=True)
class RewardConfig:
    """model.md section 5 rewards and section 6 routing."""
    r_collision: float = -2.0    # R_col (paper III-B)
    r_arrival: float = 2.0       # R_arr (paper III-B)
    d_safe_px: float = 100.0     # paper III-B
    k: float = 1.3               # eq. 9 offset: 0.3 for A-RM-STDP, 1.3 for M-RM-STDP (presets)
    d_tar_px: float = 200.0      # paper III-B
    r3_offset: float = 1.0       # eq. 10's constant
    routing: str = 'fine'        # 'fine' (model.md section 6 signs) or 'global' (the paper's poor ablation)
    # Which side an obstacle is on (model.md section 5.2 Choice): 'nearest_reading', the
    # side of the nearest beam in px; 'nearest_interval' (section 10.2), the side of the
    # nearest beam as the network sees it, its interval, so two readings it cannot tell
    # apart never get opposite rewards.
    side_rule: str = 'nearest_reading'
    # Extensions (model.md section 10.2); the defaults are the paper's eq. 10.
    # 'one_sided': r3 to the motor that turns towards the target; 'push_pull': -r3 to the
    # other motor too, the form the paper gives r1 and r2.
    target_reward: str = 'one_sided'
    # 'within_d_tar': r3 only closer than d_tar_px; 'everywhere': beyond it too, where its
    # distance term is 0 and r3 is r3_offset.
    target_reward_range: str = 'within_d_tar'

    def __post_init__(self):
        _choices(self, {'routing': ('fine', 'global'),
                        'side_rule': ('nearest_reading', 'nearest_interval'),
                        'target_reward': ('one_sided', 'push_pull'),
                        'target_reward_range': ('within_d_tar', 'everywhere')})
        _positive(self, ('d_safe_px', 'd_tar_px'))


@dataclass(frozen=True)
class SteeringConfig:
    """Motor rates -> steering angle (model.md section 7)."""
    gain_deg_per_hz: float = 1.0     # the paper's theta = freq_l - freq_r, one degree per Hz
    max_theta_deg: float = 90.0      # model.md section 7 clip
    movement_threshold_deg: float = 1.0   # N_mv counts steps with |theta| above this

    def __post_init__(self):
        _positive(self, ('gain_deg_per_hz', 'max_theta_deg'))
        _require(self.movement_threshold_deg >= 0, 'SteeringConfig.movement_threshold_deg',
                 f'must be >= 0, got {self.movement_threshold_deg}')


@dataclass(frozen=True)
class SNNConfig:
    """One SNN method: everything `SNNAgent` and `rewards.group_rewards` need."""
    method: str = 'S4'
    network: NetworkConfig = field(default_factory=NetworkConfig)
    neuron: NeuronConfig = field(default_factory=NeuronConfig)
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    plasticity: PlasticityConfig = field(default_factory=PlasticityConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    steering: SteeringConfig = field(default_factory=SteeringConfig)


def to_dict(cfg):
    """A plain nested dict (YAML/JSON-ready) of a config dataclass."""
    return dataclasses.asdict(cfg)


def from_dict(cls, data, where=None):
    """Build dataclass `cls` from a nested dict, naming any unknown key or bad type."""
    where = where or cls.__name__
    if not isinstance(data, dict):
        raise ConfigError(f'{where}: expected a mapping, got {type(data).__name__}')
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(f'{where}: unknown key(s) {unknown}; known: {sorted(fields)}')
    values = {}
    for name, value in data.items():
        values[name] = _coerce(fields[name].type, value, f'{where}.{name}')
    return cls(**values)


def _coerce(kind, value, where):
    if dataclasses.is_dataclass(kind):
        return from_dict(kind, value, where)
    if kind is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        _require(math.isfinite(value), where, f'must be finite, got {value}')
        return float(value)
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise ConfigError(f'{where}: expected {kind.__name__}, got {value!r}')
    return value


def merge(base, overrides, where=None):
    """`base` (a config dataclass) with nested or dotted `overrides` applied."""
    where = where or type(base).__name__
    if not overrides:
        return base
    if not isinstance(overrides, dict):
        raise ConfigError(f'{where}: overrides must be a mapping, got {type(overrides).__name__}')
    data = to_dict(base)
    for key, value in overrides.items():
        _set_path(data, str(key).split('.'), value, where)
    return from_dict(type(base), data, where)


def _set_path(data, path, value, where):
    head, rest = path[0], path[1:]
    if head not in data:
        raise ConfigError(f'{where}: unknown key {head!r}; known: {sorted(data)}')
    if rest or (isinstance(value, dict) and isinstance(data[head], dict)):
        if not isinstance(data[head], dict):
            raise ConfigError(f'{where}.{head}: is a value, not a section')
        items = [(rest, value)] if rest else [([k], v) for k, v in value.items()]
        for sub_path, sub_value in items:
            _set_path(data[head], [str(p) for p in sub_path], sub_value, f'{where}.{head}')
    else:
        data[head] = value


def to_yaml(cfg):
    """The config as YAML text (round-trips through `from_yaml`)."""
    return yaml.safe_dump(to_dict(cfg), sort_keys=False)


def from_yaml(text, cls=SNNConfig):
    """A full config from YAML text (what `to_yaml` writes)."""
    return from_dict(cls, yaml.safe_load(text) or {})


def load_overrides(path):
    """A YAML file of (nested or dotted) overrides, e.g. for `snn-nav run --config`."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ConfigError(f'{path}: cannot read overrides: {error}') from error
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f'{path}: expected a mapping of overrides, got {type(data).__name__}')
    return data


def preset_layers(name):
    """The overrides of preset file `name` (snn_nav/snn/presets/NAME.yaml), as a list
    applied in order.

    A preset may start from others (`extends: [S4, goal_seeking]`): their layers come
    first, so an extended preset states only what it adds.
    """
    overrides = load_overrides(PRESETS_DIR / f'{name}.yaml')
    bases = overrides.pop('extends', [])
    bases = [bases] if isinstance(bases, str) else bases
    return [layer for base in bases for layer in preset_layers(base)] + [overrides]


def snn_config(method, overrides=None):
    """The SNNConfig of preset `method` (SNN_METHODS) with optional overrides applied."""
    one_of(method, SNN_METHODS, 'method')
    cfg = SNNConfig(method=method)
    for layer in preset_layers(method):
        cfg = merge(cfg, layer, f'preset {method}')
    return merge(cfg, overrides, method)
