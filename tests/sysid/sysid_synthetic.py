"""Shared helpers for the sysid tests: short synthetic records from known systems.

A uniquely named module (not conftest.py) so ``import`` cannot pick up another
test folder's helpers.
"""

import dataclasses

import numpy as np

from drake_cassie.sysid import _lti
from drake_cassie.sysid.excitation import CompositeSchedule, composite_excitation

SHORT_SCHEDULE = CompositeSchedule(step_duration=40.0, ramp_duration=30.0, chirp_duration=30.0)
"""100 s instead of the paper's 500 s, so the suite stays fast."""


@dataclasses.dataclass
class SyntheticRecord:
    timepts: np.ndarray
    inputs: np.ndarray
    outputs: np.ndarray
    clean_outputs: np.ndarray


def make_record(numerator, denominator, *, seed=0, sample_rate_hz=200.0, noise_sigma=0.01,
                oscillation_amplitude=0.0, oscillation_hz=1.25, amplitude_range=(-1.0, 1.0),
                nominal=0.0, output_bias=0.0, schedule=SHORT_SCHEDULE) -> SyntheticRecord:
    """Composite excitation through num/den (exact FOH), plus noise, oscillation and bias."""
    rng = np.random.default_rng(seed)
    excitation = composite_excitation(sample_rate_hz, amplitude_range=amplitude_range,
                                      nominal=nominal, rng=rng, schedule=schedule)
    timepts, inputs = excitation.timepts, excitation.values[:, 0]
    clean = _lti.simulate_tf(numerator, denominator, 1.0 / sample_rate_hz, inputs) + output_bias
    noise = rng.normal(0.0, noise_sigma, timepts.size)
    noise += oscillation_amplitude * np.sin(2 * np.pi * oscillation_hz * timepts + rng.uniform(0, 6.28))
    return SyntheticRecord(timepts, inputs, clean + noise, clean)

