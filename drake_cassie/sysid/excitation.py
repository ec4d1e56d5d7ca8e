"""Excitation signals for identification experiments.

Random steps, random ramps, a linear chirp and the paper's composite of the
three (steps 0-200 s, ramps 200-400 s, chirp 0 -> 1 Hz over 400-500 s), as
NumPy arrays sampled on a uniform time grid and as Drake source systems.
Paired chirp experiments (one or two channels chirped, the others held at
their nominal values) feed the decoupling test in :mod:`.analysis`.

Conventions: time in s, frequency in Hz, signal values in the channel's own
units. ``amplitude_range = (low, high)`` is an offset from ``nominal``: a
random level is drawn uniformly from ``nominal + [low, high]``. Randomness
comes only from the ``numpy.random.Generator`` passed in.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
import scipy.signal

from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial


class ExcitationError(ValueError):
    """An excitation signal was requested with inconsistent parameters."""


# ----- specifications ----------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class ChirpSpec:
    """A linear chirp: frequency rises from start to end frequency over the duration.

    Attributes:
        start_time: time the sweep begins (s).
        duration: sweep length (s).
        start_frequency_hz: instantaneous frequency at ``start_time`` (Hz).
        end_frequency_hz: instantaneous frequency at ``start_time + duration`` (Hz).
    """

    start_time: float
    duration: float
    start_frequency_hz: float = 0.0
    end_frequency_hz: float = 1.0

    def __post_init__(self):
        if not self.duration > 0.0:
            raise ExcitationError(f"chirp duration must be > 0 s; received {self.duration}")
        if self.start_frequency_hz < 0.0 or self.end_frequency_hz < 0.0:
            raise ExcitationError(
                "chirp frequencies must be >= 0 Hz; received "
                f"{self.start_frequency_hz} -> {self.end_frequency_hz}")

    @property
    def end_time(self) -> float:
        """Time the sweep ends (s)."""
        return self.start_time + self.duration

    @property
    def sweep_rate_hz_per_s(self) -> float:
        """d(frequency)/dt of the sweep (Hz/s)."""
        return (self.end_frequency_hz - self.start_frequency_hz) / self.duration

    def instantaneous_frequency_hz(self, times) -> np.ndarray:
        """Instantaneous frequency (Hz) at ``times`` (s); clipped to the sweep."""
        tau = np.clip(np.asarray(times, dtype=float) - self.start_time, 0.0, self.duration)
        return self.start_frequency_hz + self.sweep_rate_hz_per_s * tau

    def time_at_frequency(self, frequency_hz: float) -> float:
        """Time (s) at which the sweep passes ``frequency_hz`` (clipped to the sweep)."""
        if self.sweep_rate_hz_per_s == 0.0:
            return self.end_time
        tau = (frequency_hz - self.start_frequency_hz) / self.sweep_rate_hz_per_s
        return self.start_time + float(np.clip(tau, 0.0, self.duration))

    def phase(self, times) -> np.ndarray:
        """Phase (rad) of the sweep at ``times`` (s), zero at ``start_time``."""
        tau = np.asarray(times, dtype=float) - self.start_time
        return 2.0 * np.pi * (self.start_frequency_hz * tau + 0.5 * self.sweep_rate_hz_per_s * tau ** 2)


@dataclasses.dataclass(frozen=True)
class CompositeSchedule:
    """Durations (s) and shape parameters of the paper's composite excitation.

    Defaults follow Li et al. (RSS 2022): random steps for 200 s, random ramps
    for 200 s, then a linear chirp 0 -> 1 Hz for 100 s.
    """

    step_duration: float = 200.0
    ramp_duration: float = 200.0
    chirp_duration: float = 100.0
    step_hold_time_range: tuple[float, float] = (2.0, 6.0)     # s per level
    ramp_segment_time_range: tuple[float, float] = (2.0, 6.0)  # s per ramp
    chirp_start_frequency_hz: float = 0.0
    chirp_end_frequency_hz: float = 1.0

    @property
    def total_duration(self) -> float:
        """Length of the whole composite (s)."""
        return self.step_duration + self.ramp_duration + self.chirp_duration

    @property
    def chirp(self) -> ChirpSpec:
        """The chirp segment, relative to the start of the composite."""
        return ChirpSpec(start_time=self.step_duration + self.ramp_duration,
                         duration=self.chirp_duration,
                         start_frequency_hz=self.chirp_start_frequency_hz,
                         end_frequency_hz=self.chirp_end_frequency_hz)


@dataclasses.dataclass(frozen=True)
class ChannelExcitation:
    """How one input channel is excited.

    Attributes:
        name: channel name (e.g. ``"vx_desired"``).
        nominal: value held when the channel is not excited (channel units).
        amplitude_range: (low, high) offset from ``nominal`` spanned by the
            random steps and ramps; the chirp oscillates over the same span.
    """

    name: str
    nominal: float = 0.0
    amplitude_range: tuple[float, float] = (-1.0, 1.0)

    def __post_init__(self):
        _check_amplitude_range(self.amplitude_range)

    @property
    def chirp_center(self) -> float:
        """Mean value of the chirp (channel units)."""
        return self.nominal + 0.5 * (self.amplitude_range[0] + self.amplitude_range[1])

    @property
    def chirp_amplitude(self) -> float:
        """Half peak-to-peak of the chirp (channel units)."""
        return 0.5 * (self.amplitude_range[1] - self.amplitude_range[0])


@dataclasses.dataclass
class Excitation:
    """A sampled multi-channel excitation.

    Attributes:
        timepts: uniformly spaced sample times, shape (N,) (s).
        values: input samples, shape (N, num_channels) (channel units).
        names: channel names, in column order.
        chirp: the chirp segment, if the record contains one.
        chirped_channels: names of the channels that carry the chirp.
    """

    timepts: np.ndarray
    values: np.ndarray
    names: list[str]
    chirp: ChirpSpec | None = None
    chirped_channels: tuple[str, ...] = ()

    @property
    def sample_rate_hz(self) -> float:
        return 1.0 / (self.timepts[1] - self.timepts[0])

    def column(self, name: str) -> np.ndarray:
        """Samples of channel ``name``, shape (N,)."""
        if name not in self.names:
            raise KeyError(f"channel '{name}' not found. Valid names are: {self.names}")
        return self.values[:, self.names.index(name)]


# ----- primitive signals ---------------------------------------------------------
def uniform_timepts(duration: float, sample_rate_hz: float, start_time: float = 0.0) -> np.ndarray:
    """Sample times ``start_time + k / sample_rate_hz`` covering [start, start + duration) (s)."""
    if not duration > 0.0:
        raise ExcitationError(f"duration must be > 0 s; received {duration}")
    if not sample_rate_hz > 0.0:
        raise ExcitationError(f"sample_rate_hz must be > 0; received {sample_rate_hz}")
    num_samples = int(round(duration * sample_rate_hz))
    return start_time + np.arange(num_samples) / sample_rate_hz


def random_steps(timepts, *, amplitude_range: tuple[float, float], rng: np.random.Generator,
                 nominal: float = 0.0, hold_time_range: tuple[float, float] = (2.0, 6.0)) -> np.ndarray:
    """Piecewise-constant random levels on ``timepts`` (s).

    Each level is drawn uniformly from ``nominal + amplitude_range`` and held
    for a duration drawn uniformly from ``hold_time_range`` (s).
    """
    timepts = _check_timepts(timepts)
    _check_amplitude_range(amplitude_range)
    switch_times, levels = _random_knots(timepts, amplitude_range, nominal, hold_time_range, rng)
    index = np.searchsorted(switch_times, timepts, side="right") - 1
    return levels[index]


def random_ramps(timepts, *, amplitude_range: tuple[float, float], rng: np.random.Generator,
                 nominal: float = 0.0, segment_time_range: tuple[float, float] = (2.0, 6.0),
                 start_value: float | None = None) -> np.ndarray:
    """Piecewise-linear random ramps on ``timepts`` (s).

    Knot values are drawn uniformly from ``nominal + amplitude_range``; knots
    are spaced by durations drawn from ``segment_time_range`` (s). The first
    knot is ``start_value`` (default ``nominal``).
    """
    timepts = _check_timepts(timepts)
    _check_amplitude_range(amplitude_range)
    knot_times, levels = _random_knots(timepts, amplitude_range, nominal, segment_time_range, rng)
    knot_times = np.append(knot_times, max(timepts[-1], knot_times[-1]) + 1.0)
    levels = np.append(levels, nominal + rng.uniform(*amplitude_range))
    levels[0] = nominal if start_value is None else start_value
    return np.interp(timepts, knot_times, levels)


def linear_chirp(timepts, *, amplitude: float, nominal: float = 0.0,
                 start_frequency_hz: float = 0.0, end_frequency_hz: float = 1.0,
                 chirp: ChirpSpec | None = None) -> np.ndarray:
    """``nominal + amplitude * sin(phase)`` with linearly rising frequency.

    By default the sweep runs from ``timepts[0]`` to ``timepts[-1]``; pass
    ``chirp`` to place it explicitly (samples outside it hold the end values).
    The signal starts at ``nominal`` with zero phase, so it joins a preceding
    constant without a jump. The sweep is ``scipy.signal.chirp(method="linear")``
    with ``phi=-90`` degrees (cos(phase - 90 deg) = sin(phase)).
    """
    timepts = _check_timepts(timepts)
    if chirp is None:
        chirp = ChirpSpec(start_time=float(timepts[0]), duration=float(timepts[-1] - timepts[0]),
                          start_frequency_hz=start_frequency_hz, end_frequency_hz=end_frequency_hz)
    since_start = np.clip(timepts, chirp.start_time, chirp.end_time) - chirp.start_time
    sweep = scipy.signal.chirp(since_start, f0=chirp.start_frequency_hz, t1=chirp.duration,
                               f1=chirp.end_frequency_hz, method="linear", phi=-90.0)
    return nominal + amplitude * sweep


# ----- composites ------------------------------------------------------------------
def composite_excitation(sample_rate_hz: float, *, amplitude_range: tuple[float, float],
                         rng: np.random.Generator, nominal: float = 0.0,
                         schedule: CompositeSchedule = CompositeSchedule(),
                         name: str = "u") -> Excitation:
    """The paper's single-channel composite: random steps, random ramps, chirp.

    Args:
        sample_rate_hz: sample rate of the returned arrays (Hz), e.g. 2000.
        amplitude_range: (low, high) offset from ``nominal`` (channel units).
        rng: source of randomness.
        nominal: centre value of the channel (channel units).
        schedule: segment durations and shape; default 200 s / 200 s / 100 s.
        name: channel name.

    Returns:
        An :class:`Excitation` with one column; its ``chirp`` locates the sweep.
    """
    timepts = uniform_timepts(schedule.total_duration, sample_rate_hz)
    values = np.empty_like(timepts)
    step_end, ramp_end = schedule.step_duration, schedule.step_duration + schedule.ramp_duration
    in_steps = timepts < step_end
    in_ramps = (timepts >= step_end) & (timepts < ramp_end)
    in_chirp = timepts >= ramp_end
    if in_steps.any():
        values[in_steps] = random_steps(timepts[in_steps], amplitude_range=amplitude_range,
                                        rng=rng, nominal=nominal,
                                        hold_time_range=schedule.step_hold_time_range)
    if in_ramps.any():
        start = values[in_steps][-1] if in_steps.any() else nominal
        values[in_ramps] = random_ramps(timepts[in_ramps], amplitude_range=amplitude_range,
                                        rng=rng, nominal=nominal,
                                        segment_time_range=schedule.ramp_segment_time_range,
                                        start_value=start)
    channel = ChannelExcitation(name, nominal, tuple(amplitude_range))
    if in_chirp.any():
        values[in_chirp] = linear_chirp(timepts[in_chirp], amplitude=channel.chirp_amplitude,
                                        nominal=channel.chirp_center, chirp=schedule.chirp)
    return Excitation(timepts=timepts, values=values[:, None], names=[name],
                      chirp=schedule.chirp, chirped_channels=(name,))


def multichannel_composite_excitation(sample_rate_hz: float, channels: Sequence[ChannelExcitation],
                                      *, rng: np.random.Generator, excited: Sequence[str] | None = None,
                                      schedule: CompositeSchedule = CompositeSchedule()) -> Excitation:
    """Composite excitation on the ``excited`` channels (default: all), nominal elsewhere.

    Each excited channel gets its own independent random steps and ramps and
    the same chirp (in phase). Columns follow the order of ``channels``.
    """
    names = _channel_names(channels)
    excited = list(names if excited is None else excited)
    _check_known(excited, names)
    timepts = uniform_timepts(schedule.total_duration, sample_rate_hz)
    values = np.empty((timepts.size, len(channels)))
    for column, channel in enumerate(channels):
        if channel.name in excited:
            values[:, column] = composite_excitation(
                sample_rate_hz, amplitude_range=channel.amplitude_range, rng=rng,
                nominal=channel.nominal, schedule=schedule).values[:, 0]
        else:
            values[:, column] = channel.nominal
    return Excitation(timepts=timepts, values=values, names=names, chirp=schedule.chirp,
                      chirped_channels=tuple(excited))


def chirp_experiment(sample_rate_hz: float, channels: Sequence[ChannelExcitation],
                     chirped: Sequence[str], *, duration: float = 100.0,
                     start_frequency_hz: float = 0.0, end_frequency_hz: float = 1.0,
                     lead_in: float = 0.0) -> Excitation:
    """Chirp the ``chirped`` channels together, hold the others at nominal.

    A chirped channel oscillates about the centre of its amplitude range
    (``nominal`` for a symmetric range) with half its span as amplitude.

    Args:
        sample_rate_hz: sample rate (Hz).
        channels: all input channels, in column order.
        chirped: names of the channels that carry the (in-phase) chirp.
        duration: length of the sweep (s).
        start_frequency_hz, end_frequency_hz: sweep range (Hz).
        lead_in: constant nominal segment before the sweep (s), e.g. to let a
            walking controller settle.
    """
    names = _channel_names(channels)
    chirped = list(chirped)
    if not chirped:
        raise ExcitationError("chirp_experiment needs at least one chirped channel; received none")
    _check_known(chirped, names)
    timepts = uniform_timepts(duration + lead_in, sample_rate_hz)
    chirp = ChirpSpec(start_time=lead_in, duration=duration, start_frequency_hz=start_frequency_hz,
                      end_frequency_hz=end_frequency_hz)
    values = np.empty((timepts.size, len(channels)))
    for column, channel in enumerate(channels):
        if channel.name in chirped:
            sweep = linear_chirp(timepts, amplitude=channel.chirp_amplitude,
                                 nominal=channel.chirp_center, chirp=chirp)
            values[:, column] = np.where(timepts < lead_in, channel.nominal, sweep)
        else:
            values[:, column] = channel.nominal
    return Excitation(timepts=timepts, values=values, names=names, chirp=chirp,
                      chirped_channels=tuple(chirped))


def paired_chirp_experiments(sample_rate_hz: float, channels: Sequence[ChannelExcitation], *,
                             duration: float = 100.0, start_frequency_hz: float = 0.0,
                             end_frequency_hz: float = 1.0,
                             lead_in: float = 0.0) -> dict[tuple[str, str], Excitation]:
    """All experiments of the decoupling test, keyed ``(fitted_channel, extra_channel)``.

    ``(a, a)`` chirps channel ``a`` alone (the data a channel's model is
    fitted on); ``(a, b)`` chirps ``a`` and ``b`` together (the test data for
    the coupling of ``b`` into ``a``'s output). Pairs are symmetric, so each
    unordered pair is generated once and shared.
    """
    names = _channel_names(channels)
    experiments: dict[tuple[str, str], Excitation] = {}
    for i, first in enumerate(names):
        for second in names[i:]:
            chirped = [first] if first == second else [first, second]
            experiment = chirp_experiment(sample_rate_hz, channels, chirped, duration=duration,
                                          start_frequency_hz=start_frequency_hz,
                                          end_frequency_hz=end_frequency_hz, lead_in=lead_in)
            experiments[(first, second)] = experiment
            experiments[(second, first)] = experiment
    return experiments


# ----- Drake sources -----------------------------------------------------------------
def make_excitation_source(timepts, values, *, interpolation: str = "first_order_hold",
                           compress: bool = True) -> TrajectorySource:
    """A Drake ``TrajectorySource`` that replays sampled excitation.

    Args:
        timepts: sample times, shape (N,) (s), strictly increasing.
        values: samples, shape (N,) or (N, num_channels).
        interpolation: ``"first_order_hold"`` (linear between samples) or
            ``"zero_order_hold"``.
        compress: drop samples that linear interpolation reproduces exactly
            (interior points of steps and ramps), which makes long records of
            steps and ramps cheap to build. Lossless for first-order hold.

    Returns:
        A ``TrajectorySource`` with one vector output of size num_channels;
        it holds the end values outside [timepts[0], timepts[-1]].
    """
    timepts = _check_timepts(timepts)
    values = np.asarray(values, dtype=float)
    if values.ndim == 1:
        values = values[:, None]
    if values.ndim != 2 or values.shape[0] != timepts.size:
        raise ExcitationError(f"values must have shape ({timepts.size},) or ({timepts.size}, k); "
                              f"received {values.shape}")
    if not np.all(np.isfinite(values)):
        raise ExcitationError("values contain NaN or inf")
    if interpolation == "first_order_hold":
        if compress:
            keep = _non_collinear_samples(timepts, values)
            timepts, values = timepts[keep], values[keep]
        trajectory = PiecewisePolynomial.FirstOrderHold(timepts, values.T)
    elif interpolation == "zero_order_hold":
        if compress:
            keep = np.ones(timepts.size, dtype=bool)
            keep[1:] = np.any(np.diff(values, axis=0) != 0.0, axis=1)
            keep[-1] = True
            timepts, values = timepts[keep], values[keep]
        trajectory = PiecewisePolynomial.ZeroOrderHold(timepts, values.T)
    else:
        raise ExcitationError(f"interpolation '{interpolation}' not supported. Valid choices are: "
                              "['first_order_hold', 'zero_order_hold']")
    return TrajectorySource(trajectory=trajectory, output_derivative_order=0,
                            zero_derivatives_beyond_limits=True)


# ----- helpers -------------------------------------------------------------------------
def _check_timepts(timepts) -> np.ndarray:
    timepts = np.asarray(timepts, dtype=float)
    if timepts.ndim != 1 or timepts.size < 2:
        raise ExcitationError(f"timepts must be a 1-D array of at least 2 times; received shape "
                              f"{timepts.shape}")
    if not np.all(np.diff(timepts) > 0.0):
        raise ExcitationError("timepts must be strictly increasing")
    return timepts


def _check_amplitude_range(amplitude_range) -> None:
    if len(amplitude_range) != 2 or not amplitude_range[0] <= amplitude_range[1]:
        raise ExcitationError(f"amplitude_range must be (low, high) with low <= high; received "
                              f"{amplitude_range}")


def _check_duration_range(duration_range, what: str) -> None:
    if len(duration_range) != 2 or not 0.0 < duration_range[0] <= duration_range[1]:
        raise ExcitationError(f"{what} must be (shortest, longest) with 0 < shortest <= longest s; "
                              f"received {duration_range}")


def _random_knots(timepts, amplitude_range, nominal, duration_range, rng):
    _check_duration_range(duration_range, "hold/segment time range")
    span = timepts[-1] - timepts[0]
    expected = int(np.ceil(span / duration_range[0])) + 2
    durations = rng.uniform(*duration_range, size=expected)
    knot_times = timepts[0] + np.concatenate([[0.0], np.cumsum(durations)])
    knot_times = knot_times[: np.searchsorted(knot_times, timepts[-1], side="right")]
    levels = nominal + rng.uniform(*amplitude_range, size=knot_times.size)
    return knot_times, levels


def _non_collinear_samples(timepts: np.ndarray, values: np.ndarray) -> np.ndarray:
    keep = np.ones(timepts.size, dtype=bool)
    if timepts.size > 2:
        slopes = np.diff(values, axis=0) / np.diff(timepts)[:, None]
        scale = np.maximum(np.abs(slopes[1:]), np.abs(slopes[:-1])) + 1.0
        keep[1:-1] = np.any(np.abs(np.diff(slopes, axis=0)) > 1e-9 * scale, axis=1)
    return keep


def _channel_names(channels: Sequence[ChannelExcitation]) -> list[str]:
    names = [c.name for c in channels]
    if len(set(names)) != len(names):
        raise ExcitationError(f"channel names must be unique; received {names}")
    return names


def _check_known(requested: Sequence[str], names: list[str]) -> None:
    unknown = [n for n in requested if n not in names]
    if unknown:
        raise ExcitationError(f"channels {unknown} not found. Valid names are: {names}")
