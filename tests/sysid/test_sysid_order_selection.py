"""Order selection: the simplest adequate structure; Hankel singular values."""

import numpy as np

from drake_cassie.sysid.model import IdentifiedTransferFunction
from drake_cassie.sysid.order_selection import hankel_singular_values, select_order

from drake_cassie.sysid.excitation import CompositeSchedule

from sysid_synthetic import make_record

SIXTY_SECONDS = CompositeSchedule(step_duration=25.0, ramp_duration=20.0, chirp_duration=15.0)


def test_prefers_the_simplest_adequate_order():
    """2-pole, 0-zero system plus stepping-like oscillation: (2, 0) is chosen, 1-pole fits are clearly worse."""
    record = make_record([4.0], [1.0, 2.0, 4.0], seed=11, noise_sigma=0.02, oscillation_amplitude=0.05,
                         sample_rate_hz=100.0, schedule=SIXTY_SECONDS)
    selection = select_order(record.timepts, record.inputs, record.outputs, max_poles=3)
    assert selection.chosen.structure == (2, 0)
    assert selection.min_damping_ratio == 0.05
    assert len(selection.candidates) == 1 + 2 + 3
    first_order = next(c for c in selection.candidates if c.structure == (1, 0))
    assert first_order.fit_percent < selection.best.fit_percent - 5.0
    assert selection.chosen.fit_percent >= selection.best.fit_percent - selection.tolerance_percent
    assert "*" in selection.table() and "chosen: 2 poles, 0 zeros" in selection.table()


def test_hankel_singular_values_of_first_order_system():
    """b / (s + a) has the single Hankel singular value |b| / (2a)."""
    model = IdentifiedTransferFunction(np.array([3.0]), np.array([1.0, 2.0]), "u", "y")
    np.testing.assert_allclose(hankel_singular_values(model), [3.0 / 4.0])


def test_hankel_singular_values_are_invariant_and_sorted():
    """HSVs of the paper's z model are descending; the near pole-zero cancellation shows as a tiny third value."""
    model = IdentifiedTransferFunction(np.array([145.9, 37.55]), np.array([1, 46.43, 161, 38.38]),
                                       "z_desired", "z")
    values = hankel_singular_values(model)
    assert np.all(np.diff(values) < 0.0)
    assert values[2] < 1e-3 * values[0]


def test_hankel_singular_values_are_nan_for_unstable_model():
    """An unstable model has no Gramians: NaN values, one per pole."""
    model = IdentifiedTransferFunction(np.array([1.0]), np.array([1.0, 0.0, -1.0]), "u", "y")
    values = hankel_singular_values(model)
    assert values.shape == (2,) and np.all(np.isnan(values))
