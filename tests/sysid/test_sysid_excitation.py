"""Excitation signals: composite segments, chirp, reproducibility, Drake sources, paired chirps."""

import numpy as np
import pytest

from pydrake.systems.analysis import Simulator

from drake_cassie.sysid.excitation import (ChannelExcitation, ChirpSpec, CompositeSchedule,
                                           chirp_experiment,
                                           ExcitationError, composite_excitation, linear_chirp,
                                           make_excitation_source, paired_chirp_experiments,
                                           random_ramps, random_steps, uniform_timepts)

SCHEDULE = CompositeSchedule(step_duration=40.0, ramp_duration=40.0, chirp_duration=20.0)


def test_composite_segments_have_the_paper_shapes():
    """Steps are piecewise constant, ramps continuous, both within nominal + range."""
    excitation = composite_excitation(100.0, amplitude_range=(-0.2, 0.1), nominal=0.98,
                                      rng=np.random.default_rng(3), schedule=SCHEDULE)
    t, u = excitation.timepts, excitation.values[:, 0]
    assert t.size == 10_000 and excitation.sample_rate_hz == pytest.approx(100.0)
    steps, ramps = u[t < 40.0], u[(t >= 40.0) & (t < 80.0)]
    assert np.all((steps >= 0.78 - 1e-12) & (steps <= 1.08 + 1e-12))
    assert np.all((ramps >= 0.78 - 1e-12) & (ramps <= 1.08 + 1e-12))
    assert np.count_nonzero(np.diff(steps)) < 40 / 2.0          # holds of >= 2 s
    assert np.max(np.abs(np.diff(ramps))) < 0.3 / 2.0 * 0.01 + 1e-12  # slope <= span / 2 s
    assert excitation.chirp == ChirpSpec(80.0, 20.0, 0.0, 1.0)


def test_chirp_sweeps_linearly_from_start_to_end_frequency():
    """A 0 -> 1 Hz chirp over 100 s completes 50 cycles and starts at nominal."""
    t = uniform_timepts(100.0, 200.0)
    u = linear_chirp(t, amplitude=2.0, nominal=0.5)
    assert u[0] == pytest.approx(0.5)
    upward_crossings = np.count_nonzero((u[:-1] < 0.5) & (u[1:] >= 0.5))
    assert upward_crossings == pytest.approx(50, abs=1)
    spec = ChirpSpec(start_time=400.0, duration=100.0)
    assert spec.instantaneous_frequency_hz(460.0) == pytest.approx(0.6)
    assert spec.time_at_frequency(0.6) == pytest.approx(460.0)


def test_chirp_is_the_sine_of_the_documented_phase():
    """linear_chirp (scipy.signal.chirp, phi = -90 deg) is nominal + A sin(ChirpSpec.phase), to 1e-11 A."""
    spec = ChirpSpec(start_time=5.0, duration=100.0, start_frequency_hz=0.2, end_frequency_hz=8.0)
    t = uniform_timepts(110.0, 2000.0)
    expected = 0.5 + 2.0 * np.sin(spec.phase(np.clip(t, spec.start_time, spec.end_time)))
    np.testing.assert_allclose(linear_chirp(t, amplitude=2.0, nominal=0.5, chirp=spec), expected,
                               rtol=0.0, atol=2.0 * 1e-11)


def test_seeded_generator_reproduces_the_signal():
    """The same seed gives the same excitation; another seed a different one."""
    def draw(seed):
        return composite_excitation(50.0, amplitude_range=(-1, 1), rng=np.random.default_rng(seed),
                                    schedule=SCHEDULE).values
    np.testing.assert_array_equal(draw(5), draw(5))
    assert not np.array_equal(draw(5), draw(6))


def test_drake_source_replays_the_samples():
    """make_excitation_source outputs the samples (and linear interpolation between them)."""
    t = uniform_timepts(20.0, 100.0)
    rng = np.random.default_rng(0)
    values = np.column_stack([random_steps(t, amplitude_range=(-1, 1), rng=rng),
                              random_ramps(t, amplitude_range=(0, 2), rng=rng)])
    source = make_excitation_source(t, values)
    simulator = Simulator(source)
    context = simulator.get_mutable_context()
    for time in (0.0, 3.17, 7.005, 19.99):
        context.SetTime(time)
        expected = [np.interp(time, t, values[:, k]) for k in range(2)]
        np.testing.assert_allclose(source.get_output_port().Eval(context), expected, atol=1e-12)
    assert source.get_output_port().size() == 2


def test_paired_chirp_experiments_cover_the_decoupling_table():
    """Diagonal keys chirp one channel, off-diagonal keys two; the rest sit at nominal."""
    channels = [ChannelExcitation("a", 0.0, (-1, 1)), ChannelExcitation("b", 0.98, (-0.1, 0.1)),
                ChannelExcitation("c", 0.0, (-0.5, 0.5))]
    experiments = paired_chirp_experiments(50.0, channels, duration=10.0)
    assert len(experiments) == 9
    single, pair = experiments[("b", "b")], experiments[("a", "c")]
    assert single.chirped_channels == ("b",) and set(pair.chirped_channels) == {"a", "c"}
    np.testing.assert_array_equal(single.column("a"), 0.0)
    assert np.ptp(single.column("b")) == pytest.approx(0.2, rel=1e-3)
    np.testing.assert_array_equal(pair.column("b"), 0.98)
    assert experiments[("c", "a")] is pair


def test_bad_parameters_raise_clear_errors():
    """An inverted amplitude range or unknown channel raises ExcitationError."""
    with pytest.raises(ExcitationError, match="low <= high"):
        ChannelExcitation("a", 0.0, (1.0, -1.0))
    with pytest.raises(ExcitationError, match="Valid names"):
        chirp_experiment(10.0, [ChannelExcitation("a")], ["nope"])
