"""Layers, Dale's law, bounds (Table I) and the per-synapse routing in both networks."""
import numpy as np
import pytest

from snn_nav.snn.config import snn_config
from snn_nav.snn.network import NO_GROUP, build_layout, initial_magnitudes, signed_weights
from snn_nav.snn.rewards import GROUP_NAMES, route


@pytest.mark.parametrize('method, n_e, n_i', [('S1', 210, 0), ('S4', 104, 104)])
def test_layer_sizes_and_halves(method, n_e, n_i):
    layout = build_layout(snn_config(method).network)
    assert layout.n_input == 210
    assert np.sum(layout.sign_input > 0) == 105 and np.sum(layout.sign_input < 0) == 105
    assert np.sum(layout.sign_hidden > 0) == n_e and np.sum(layout.sign_hidden < 0) == n_i
    for motor in (0, 1):
        half = layout.hidden_motor == motor
        assert np.sum(half & (layout.sign_hidden > 0)) == n_e // 2
        assert np.sum(half & (layout.sign_hidden < 0)) == n_i // 2
    # Each input group: 15 E then 15 I.
    assert layout.sign_input[:30].tolist() == [1.0] * 15 + [-1.0] * 15
    assert np.bincount(layout.input_group).tolist() == [30] * 7


def test_bounds_of_table_one():
    reference = build_layout(snn_config('S2').network)
    assert np.all(reference.bound_ih_mv == 5.0)
    proposed = build_layout(snn_config('S4').network)
    onto_inhibitory = proposed.sign_hidden < 0
    assert np.all(proposed.bound_ih_mv[:, onto_inhibitory] == 2.5)
    assert np.all(proposed.bound_ih_mv[:, ~onto_inhibitory] == 5.0)
    assert proposed.bound_ih_mv.mean() == pytest.approx(3.75)     # half 5 mV, half 2.5 mV
    other = build_layout(snn_config(
        'S4', {'network.reduced_bound_synapses': 'onto_hidden_E'}).network)
    assert np.all(other.bound_ih_mv[:, other.sign_hidden > 0] == 2.5)
    for layout in (reference, proposed):
        own_motor = np.eye(2, dtype=bool)[layout.hidden_motor]
        assert np.all(layout.bound_ho_mv[own_motor] == 5.0)
        assert np.all(layout.bound_ho_mv[~own_motor] == 0.0)
        assert np.all(layout.group_ho[~own_motor] == NO_GROUP)


@pytest.mark.parametrize('method', ['S1', 'S4'])
def test_initial_weights_obey_dale_and_bounds(method):
    layout = build_layout(snn_config(method).network)
    m_ih, m_ho = initial_magnitudes(layout, np.random.default_rng(0))
    assert np.all((m_ih >= 0) & (m_ih <= layout.bound_ih_mv))
    assert np.all((m_ho >= 0) & (m_ho <= layout.bound_ho_mv))
    # Uniform in [0, bound]: the mean is bound / 2 (44k draws: within 1%).
    assert (m_ih / layout.bound_ih_mv).mean() == pytest.approx(0.5, abs=0.01)
    w_ih, w_ho = signed_weights(layout.sign_input, m_ih), signed_weights(layout.sign_hidden, m_ho)
    assert np.all(w_ih[layout.sign_input > 0] >= 0) and np.all(w_ih[layout.sign_input < 0] <= 0)
    assert np.all(w_ho[layout.sign_hidden > 0] >= 0) and np.all(w_ho[layout.sign_hidden < 0] <= 0)


@pytest.mark.parametrize('method', ['S1', 'S4'])
def test_every_synapse_gets_its_motors_reward_with_the_sign_of_its_path(method):
    """model.md section 6 per synapse: r s_pre s_hidden (input-to-hidden), r s_hidden (hidden-to-motor)."""
    layout = build_layout(snn_config(method).network)
    r = np.array([0.8, -1.7])
    per_group = np.append(route(*r, 'fine'), 0.0)
    r_of_hidden = r[layout.hidden_motor]
    expected_ih = layout.sign_input[:, None] * layout.sign_hidden[None, :] * r_of_hidden[None, :]
    np.testing.assert_array_equal(per_group[layout.group_ih], expected_ih)
    own_motor = np.eye(2, dtype=bool)[layout.hidden_motor]
    expected_ho = np.where(own_motor, (layout.sign_hidden * r_of_hidden)[:, None], 0.0)
    np.testing.assert_array_equal(per_group[layout.group_ho], expected_ho)
    used = (set(np.unique(layout.group_ih)) | set(np.unique(layout.group_ho))) - {NO_GROUP}
    names = {GROUP_NAMES[g] for g in used}
    assert any('hidI' in name for name in names) == (method == 'S4')   # reference: no hid_I


def test_mirrored_initial_weights_give_the_right_half_the_left_halfs_weights_mirrored():
    from snn_nav.snn.config import snn_config
    from snn_nav.snn.network import mirror_inputs
    cfg = snn_config('S4x')
    layout = build_layout(cfg.network)
    mirror = mirror_inputs(cfg.network, layout)
    # us_right (group 0) <-> us_left (5), diagonals 1 <-> 4, front right 2 <-> front
    # left 3, distance 6 its own mirror image, target_right (7) <-> target_left (8);
    # place kept.
    assert [int(layout.input_group[mirror[30 * g + 7]]) for g in range(9)] == \
        [5, 4, 3, 2, 1, 0, 6, 8, 7]
    assert all(mirror[30 * g + 7] % 30 == 7 for g in range(9))
    m_ih, m_ho = initial_magnitudes(layout, np.random.default_rng(0), mirror)
    left, right = layout.hidden_motor == 0, layout.hidden_motor == 1
    np.testing.assert_array_equal(m_ih[:, right], m_ih[mirror][:, left])
    np.testing.assert_array_equal(m_ho[right, 1], m_ho[left, 0])
    assert np.all(m_ih <= layout.bound_ih_mv) and np.all(m_ho <= layout.bound_ho_mv)
    assert len(np.unique(m_ih[:, left])) == m_ih[:, left].size     # the left half drawn
    assert np.all(m_ho[layout.bound_ho_mv == 0] == 0)
