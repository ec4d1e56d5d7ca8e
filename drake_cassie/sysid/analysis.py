"""Analysis of identified models: structure, linearity versus frequency, decoupling.

- :func:`summarize_model`: poles, zeros, natural frequencies and damping,
  asymptotic stability, minimum phase, DC gain, -3 dB bandwidth.
- :func:`fit_versus_frequency` / :func:`estimate_cutoff_frequency`: fit %
  on successive windows of a chirp, and the frequency above which the linear
  model stops holding (the paper finds f_c ~ 0.6 Hz, about half Cassie's
  1.25 Hz stepping rate; no clear cutoff in z).
- :func:`decoupling_table` / :func:`run_decoupling_study`: each channel's
  model, fitted with only that channel chirped, scored on data where a
  second channel is chirped too; the k x k table, plus the same restricted
  to the part of the sweep below the cutoff.

Frequencies are in Hz unless a name says ``rad_s``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import scipy.optimize

from drake_cassie.sysid.errors import SysidDataError, check_signal, check_timepts
from drake_cassie.sysid.excitation import ChannelExcitation, ChirpSpec, Excitation, paired_chirp_experiments
from drake_cassie.sysid.fitting import fit_transfer_function
from drake_cassie.sysid.metrics import fit_percent, lowpass, simulate
from drake_cassie.sysid.model import IdentifiedMimoModel, IdentifiedTransferFunction

PAPER_CUTOFF_FREQUENCY_HZ = 0.6
"""Linearity cutoff reported by the paper for Cassie + learned policy (Hz)."""

DEFAULT_FIT_DROP_PERCENT = 10.0
"""The linear model 'breaks down' once window fit falls this many points below its low-frequency level."""


# ----- model structure -----------------------------------------------------------------
@dataclasses.dataclass
class ModelSummary:
    """Structural facts about one SISO model (rad/s unless stated)."""

    poles: np.ndarray
    zeros: np.ndarray
    natural_frequencies_rad_s: np.ndarray
    damping_ratios: np.ndarray
    dominant_poles: np.ndarray
    is_stable: bool
    is_minimum_phase: bool
    dc_gain: float
    bandwidth_hz: float

    def format(self) -> str:
        """Multi-line human-readable summary."""
        def roots(values):
            return ", ".join(f"{v.real:.4g}{v.imag:+.4g}j" if abs(v.imag) > 0 else f"{v.real:.4g}"
                             for v in values) or "none"
        return "\n".join([
            f"poles: {roots(self.poles)}", f"zeros: {roots(self.zeros)}",
            "natural frequencies (rad/s): " + ", ".join(f"{w:.4g}" for w in self.natural_frequencies_rad_s),
            "damping ratios: " + ", ".join(f"{z:.3g}" for z in self.damping_ratios),
            f"dominant poles: {roots(self.dominant_poles)}",
            f"asymptotically stable: {self.is_stable}; minimum phase: {self.is_minimum_phase}",
            f"DC gain: {self.dc_gain:.4g}; -3 dB bandwidth: {self.bandwidth_hz:.4g} Hz"])


def summarize_model(model: IdentifiedTransferFunction) -> ModelSummary:
    """Poles, zeros, damping, stability, minimum phase, DC gain and bandwidth of a model."""
    poles = model.poles
    natural = np.abs(poles)
    # zeta = -Re(p) / |p|, as python-control's damp(); kept by hand: scipy and
    # Drake have no such routine and python-control is not a core dependency.
    with np.errstate(divide="ignore", invalid="ignore"):
        damping = np.where(natural > 0.0, -poles.real / natural, -1.0)
    return ModelSummary(poles=poles, zeros=model.zeros, natural_frequencies_rad_s=natural,
                        damping_ratios=damping, dominant_poles=dominant_poles(model),
                        is_stable=model.is_stable, is_minimum_phase=model.is_minimum_phase,
                        dc_gain=model.dc_gain, bandwidth_hz=bandwidth(model) / (2.0 * np.pi))


def bandwidth(model: IdentifiedTransferFunction) -> float:
    """Lowest frequency (rad/s) where |G(jw)| falls to |G(0)| / sqrt(2) (-3 dB).

    NaN if the DC gain is zero or infinite, or the magnitude never falls that
    far below 1e4 x the fastest pole or zero.

    Kept by hand: scipy and Drake have no bandwidth routine. python-control's
    ``bandwidth`` (not a core dependency) runs the same search at the level
    10^(-3/20) |G(0)| rather than |G(0)| / sqrt(2); at that level this one
    returns its documented values (0.99762834511 rad/s for 1/(s+1)) to 1e-11
    relative, measured.
    """
    dc = model.dc_gain
    if not np.isfinite(dc) or dc == 0.0:
        return float("nan")
    level = abs(dc) / np.sqrt(2.0)
    roots = np.concatenate([model.poles, model.zeros])
    top = 1e4 * max(1.0, float(np.max(np.abs(roots)))) if roots.size else 1e4
    grid = np.logspace(-6, np.log10(top), 4000)
    magnitude = np.abs(model.frequency_response(grid))
    below = np.flatnonzero(magnitude < level)
    if below.size == 0:
        return float("nan")
    index = below[0]
    if index == 0:
        return float(grid[0])
    return float(scipy.optimize.brentq(
        lambda w: abs(model.frequency_response(w)) - level, grid[index - 1], grid[index]))


def dominant_poles(model: IdentifiedTransferFunction, *, relative_weight: float = 0.1) -> np.ndarray:
    """The slowest pole (or complex pair) that is not cancelled by a zero.

    A pole counts as cancelled when its modal weight |r_i / p_i| (r_i the
    residue of G at p_i: the pole's share of the step response) is below
    ``relative_weight`` x the largest. Among the others, the dominant ones
    are those nearest the imaginary axis (smallest |Re p|), conjugates
    included. Repeated poles or a pole at the origin: all poles nearest the
    axis.
    """
    poles = model.poles
    if poles.size == 0:
        return poles
    derivative = np.polyder(model.denominator)
    with np.errstate(divide="ignore", invalid="ignore"):
        residues = np.polyval(model.numerator, poles) / np.polyval(derivative, poles)
        weights = np.abs(residues / poles)
    candidates = poles
    if np.all(np.isfinite(weights)) and weights.max() > 0.0:
        candidates = poles[weights >= relative_weight * weights.max()]
    slowest = np.min(np.abs(candidates.real))
    return candidates[np.abs(np.abs(candidates.real) - slowest) <= 1e-9 * max(1.0, slowest)]


def significant_poles(model: IdentifiedTransferFunction, *, relative_weight: float = 0.1) -> np.ndarray:
    """Poles whose modal weight |r_i / p_i| is at least ``relative_weight`` x the largest."""
    poles = model.poles
    derivative = np.polyder(model.denominator)
    with np.errstate(divide="ignore", invalid="ignore"):
        residues = np.polyval(model.numerator, poles) / np.polyval(derivative, poles)
        weights = np.abs(residues / poles)
    if poles.size == 0 or not np.all(np.isfinite(weights)) or weights.max() == 0.0:
        return poles
    return poles[weights >= relative_weight * weights.max()]


def pole_relative_errors(estimated: np.ndarray, true: np.ndarray) -> np.ndarray:
    """|p_hat - p| / |p| for each true pole, matched to the nearest estimated pole."""
    estimated = np.asarray(estimated, dtype=complex)
    errors = []
    for pole in np.asarray(true, dtype=complex):
        nearest = estimated[np.argmin(np.abs(estimated - pole))] if estimated.size else np.nan
        errors.append(abs(nearest - pole) / abs(pole))
    return np.array(errors)


# ----- linearity versus frequency -------------------------------------------------------------
@dataclasses.dataclass
class FitVersusFrequency:
    """Fit % of a model on successive windows of a chirp.

    Attributes:
        window_start_s, window_end_s: window bounds (s), shape (W,).
        frequency_hz: chirp frequency at each window's centre (Hz).
        start_frequency_hz, end_frequency_hz: chirp frequency at the window bounds (Hz).
        fit_percent: free-run fit % within each window.
    """

    window_start_s: np.ndarray
    window_end_s: np.ndarray
    frequency_hz: np.ndarray
    start_frequency_hz: np.ndarray
    end_frequency_hz: np.ndarray
    fit_percent: np.ndarray

    def to_rows(self) -> list[dict]:
        return [{"window_start_s": float(a), "window_end_s": float(b), "frequency_hz": float(f),
                 "fit_percent": float(p)}
                for a, b, f, p in zip(self.window_start_s, self.window_end_s, self.frequency_hz,
                                      self.fit_percent)]


def fit_versus_frequency(model: IdentifiedTransferFunction, timepts, inputs, outputs,
                         chirp: ChirpSpec, *, window_duration: float = 10.0,
                         output_offset: float = 0.0, lowpass_cutoff_hz: float | None = None,
                         predicted=None) -> FitVersusFrequency:
    """Score the free-run prediction on consecutive windows of the chirp segment.

    Args:
        model: the SISO model.
        timepts, inputs, outputs: the record (s, input units, output units).
        chirp: where the sweep is in the record (see :class:`ChirpSpec`).
        window_duration: window length (s); 10 s of a 0->1 Hz / 100 s sweep
            spans 0.1 Hz.
        output_offset: added to the model output (see :func:`metrics.simulate`).
        lowpass_cutoff_hz: low-pass the measured output first (Hz), as the paper does for vy.
        predicted: precomputed free-run prediction on the whole record, to skip simulation.
    """
    timepts, dt = check_timepts(timepts)
    outputs = check_signal(outputs, "outputs", length=timepts.size)
    if predicted is None:
        predicted = simulate(model, timepts, inputs, output_offset=output_offset)
    if lowpass_cutoff_hz is not None:
        outputs = lowpass(outputs, 1.0 / dt, lowpass_cutoff_hz)
    if not window_duration > 0.0:
        raise ValueError(f"window_duration must be > 0 s; received {window_duration}")
    edges = np.arange(chirp.start_time, chirp.end_time + 1e-9, window_duration)
    if edges.size < 2 or timepts[0] > chirp.start_time + 1e-9 or timepts[-1] < edges[-1] - dt:
        raise SysidDataError(f"record [{timepts[0]:.3f}, {timepts[-1]:.3f}] s does not cover "
                             f"windows of {window_duration} s over the chirp "
                             f"[{chirp.start_time:.3f}, {chirp.end_time:.3f}] s")
    starts, ends, fits = edges[:-1], edges[1:], []
    for start, end in zip(starts, ends):
        window = (timepts >= start) & (timepts < end)
        try:
            fits.append(fit_percent(outputs[window], predicted[window]))
        except SysidDataError:
            fits.append(np.nan)
    centres = 0.5 * (starts + ends)
    return FitVersusFrequency(starts, ends, chirp.instantaneous_frequency_hz(centres),
                              chirp.instantaneous_frequency_hz(starts),
                              chirp.instantaneous_frequency_hz(ends), np.array(fits))


def estimate_cutoff_frequency(curve: FitVersusFrequency, *,
                              drop_percent: float = DEFAULT_FIT_DROP_PERCENT,
                              reference_frequency_hz: float | None = None) -> float:
    """Frequency (Hz) above which the window fit stays below its low-frequency level - drop.

    The reference level is the median window fit with centre frequency up to
    ``reference_frequency_hz`` (default: the lowest third of the sweep). The
    cutoff is where the curve crosses ``reference - drop_percent`` for the
    last time (linear interpolation between window centres): from there on
    every window is below the threshold. NaN if the last window is still
    above it (no cutoff within the sweep, like the paper's z channel).
    """
    frequency, fit = curve.frequency_hz, curve.fit_percent
    valid = np.isfinite(fit)
    if valid.sum() < 2:
        return float("nan")
    frequency, fit = frequency[valid], fit[valid]
    if reference_frequency_hz is None:
        reference_frequency_hz = frequency[0] + (frequency[-1] - frequency[0]) / 3.0
    reference = float(np.median(fit[frequency <= reference_frequency_hz]))
    threshold = reference - drop_percent
    above = np.flatnonzero(fit >= threshold)
    if above.size == 0:
        return float(frequency[0])
    last = above[-1]
    if last == fit.size - 1:
        return float("nan")
    f0, f1, p0, p1 = frequency[last], frequency[last + 1], fit[last], fit[last + 1]
    return float(f0 + (p0 - threshold) / (p0 - p1) * (f1 - f0))


# ----- decoupling -------------------------------------------------------------------------------
@dataclasses.dataclass
class DecouplingTable:
    """Fit % of each channel's model (row) with a second channel chirped (column).

    ``fit_percent[i, j]``: model of output i (fitted on data with only input i
    chirped) scored on data with inputs i and j chirped; the diagonal is the
    fitting accuracy. ``fit_percent_before_cutoff`` restricts scoring to the
    part of the record before the chirp passes ``cutoff_hz``.
    """

    channel_names: list[str]
    fit_percent: np.ndarray
    fit_percent_before_cutoff: np.ndarray
    cutoff_hz: float

    def format(self, *, before_cutoff: bool = False) -> str:
        """Fixed-width text table; rows = fitted channel, columns = extra chirp."""
        values = self.fit_percent_before_cutoff if before_cutoff else self.fit_percent
        width = max(10, max(len(n) for n in self.channel_names) + 2)
        header = " " * width + "".join(f"{n + ' chirp':>{width + 6}}" for n in self.channel_names)
        lines = [header]
        for name, row in zip(self.channel_names, values):
            lines.append(f"{name:<{width}}" + "".join(f"{v:>{width + 6}.2f}" for v in row))
        note = (f"(scored before the chirp reaches {self.cutoff_hz:g} Hz)" if before_cutoff
                else "(whole sweep)")
        return "\n".join(lines + [note])

    def to_dict(self) -> dict:
        return {"channel_names": self.channel_names,
                "fit_percent": self.fit_percent.tolist(),
                "fit_percent_before_cutoff": self.fit_percent_before_cutoff.tolist(),
                "cutoff_hz": self.cutoff_hz}


@dataclasses.dataclass
class ChirpRecord:
    """A chirp experiment and the measured outputs it produced (columns = output channels)."""

    excitation: Excitation
    outputs: np.ndarray


def decoupling_table(models: IdentifiedMimoModel | Sequence[IdentifiedTransferFunction],
                     records: Mapping[tuple[str, str], ChirpRecord], *,
                     cutoff_hz: float = PAPER_CUTOFF_FREQUENCY_HZ) -> DecouplingTable:
    """Score each channel's model on every paired-chirp record.

    Args:
        models: one SISO model per channel, in channel order; model i maps
            input column i to output column i. Each model's
            ``provenance["output_offset"]`` (if any) is added to its output.
        records: keyed ``(fitted_input_name, extra_input_name)`` as produced
            by :func:`excitation.paired_chirp_experiments`.
        cutoff_hz: chirp frequency that bounds the "before cutoff" scoring (Hz).
    """
    channels = list(models.channels if isinstance(models, IdentifiedMimoModel) else models)
    names = [c.input_name for c in channels]
    size = len(channels)
    table = np.full((size, size), np.nan)
    before = np.full((size, size), np.nan)
    for i, model in enumerate(channels):
        for j, extra in enumerate(names):
            key = (names[i], extra)
            if key not in records:
                raise KeyError(f"no record for {key}. Available keys are: {sorted(records)}")
            record = records[key]
            excitation = record.excitation
            column = excitation.names.index(names[i])
            predicted = simulate(model, excitation.timepts, excitation.values[:, column],
                                 output_offset=model.provenance.get("output_offset", 0.0))
            measured = np.asarray(record.outputs, dtype=float)[:, i]
            table[i, j] = fit_percent(measured, predicted)
            if excitation.chirp is not None:
                end = excitation.chirp.time_at_frequency(cutoff_hz)
                window = excitation.timepts <= end
                if window.sum() >= 2:
                    before[i, j] = fit_percent(measured[window], predicted[window])
    return DecouplingTable(names, table, before, float(cutoff_hz))


def run_decoupling_study(walker: Callable[[np.ndarray, np.ndarray], np.ndarray],
                         channels: Sequence[ChannelExcitation],
                         orders: Sequence[tuple[int, int]], *, sample_rate_hz: float,
                         duration: float = 100.0, lead_in: float = 0.0,
                         start_frequency_hz: float = 0.0, end_frequency_hz: float = 1.0,
                         cutoff_hz: float = PAPER_CUTOFF_FREQUENCY_HZ,
                         output_names: Sequence[str] | None = None, **fit_options):
    """Run the whole decoupling test against any closed loop.

    Args:
        walker: ``walker(timepts, inputs) -> outputs``; inputs shape (N, k)
            in ``channels`` order, outputs shape (N, k) (output i answers input i).
        channels: the k input channels (name, nominal, amplitude range).
        orders: (num_poles, num_zeros) per channel.
        sample_rate_hz, duration, lead_in, start/end_frequency_hz: the chirp
            experiments (see :func:`excitation.chirp_experiment`).
        cutoff_hz: for the "before cutoff" table (Hz).
        output_names: names of the outputs (default: input name without
            ``_desired``).
        **fit_options: passed to :func:`fit_transfer_function`.

    Returns:
        (DecouplingTable, list of the k fitted models).
    """
    if len(orders) != len(channels):
        raise ValueError(f"expected one (poles, zeros) per channel ({len(channels)}); "
                         f"received {len(orders)}")
    names = [c.name for c in channels]
    if output_names is None:
        output_names = [n.removesuffix("_desired") for n in names]
    experiments = paired_chirp_experiments(sample_rate_hz, channels, duration=duration,
                                           start_frequency_hz=start_frequency_hz,
                                           end_frequency_hz=end_frequency_hz, lead_in=lead_in)
    measured: dict[int, np.ndarray] = {}
    records = {}
    for key, experiment in experiments.items():
        if id(experiment) not in measured:
            measured[id(experiment)] = np.asarray(walker(experiment.timepts, experiment.values))
        records[key] = ChirpRecord(experiment, measured[id(experiment)])
    models = []
    for i, (name, (num_poles, num_zeros)) in enumerate(zip(names, orders)):
        record = records[(name, name)]
        model, _ = fit_transfer_function(
            record.excitation.timepts, record.excitation.values[:, i], record.outputs[:, i],
            num_poles, num_zeros, input_name=name, output_name=output_names[i],
            provenance={"experiment": f"chirp on {name} only"}, **fit_options)
        models.append(model)
    return decoupling_table(models, records, cutoff_hz=cutoff_hz), models
