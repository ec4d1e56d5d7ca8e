"""Identified linear models as first-class objects.

An :class:`IdentifiedTransferFunction` is one continuous-time SISO transfer
function

    G(s) = (b_0 s^m + ... + b_m) / (s^n + a_1 s^(n-1) + ... + a_n)

together with the fit figures and the provenance of the data it came from.
An :class:`IdentifiedMimoModel` stacks several of them block-diagonally (the
paper's "linear model": one decoupled channel per commanded quantity), and
converts at one boundary to a Drake ``LinearSystem`` (y = G(s) u) or
``AffineSystem`` (y = G(s) u + c, with the constant c each channel's fit
estimated, ``provenance["output_offset"]``: the model the fit % scores).

Coefficient arrays follow ``scipy.signal``: highest power of s first.
Time is in seconds, frequencies in rad/s unless a name says ``_hz``.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import field
from pathlib import Path

import numpy as np
import scipy.linalg
import scipy.signal

from pydrake.systems.primitives import AffineSystem, LinearSystem

from drake_cassie import paths
from drake_cassie.records import complex_list, json_value

PAPER_CNN_MODEL_FILE = paths.IDENTIFIED_MODELS_DIR / "paper_cnn_policy.json"
"""The paper's four CNN-policy transfer functions (Li et al., RSS 2022)."""

MODEL_FILE_FORMAT = "drake_cassie.identified_mimo_model"
MODEL_FILE_VERSION = 1


class ModelFormatError(ValueError):
    """An identified-model file or dictionary does not have the expected form."""


def _as_coefficients(values, what: str) -> np.ndarray:
    array = np.atleast_1d(np.asarray(values, dtype=float)).ravel()
    if array.size == 0:
        raise ValueError(f"{what} must have at least one coefficient; received an empty array")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{what} must be finite; received {array.tolist()}")
    return array


def _trim_leading_zeros(array: np.ndarray) -> np.ndarray:
    nonzero = np.flatnonzero(array != 0.0)
    if nonzero.size == 0:
        return np.zeros(1)
    return array[nonzero[0]:]


@dataclasses.dataclass
class IdentifiedTransferFunction:
    """A continuous-time SISO transfer function Y(s) = G(s) U(s) with its record.

    Attributes:
        numerator: s-domain numerator coefficients, highest power first.
        denominator: s-domain denominator coefficients, highest power first;
            normalised to be monic (leading coefficient 1) on construction.
        input_name: name of the input signal, e.g. ``"vx_desired"``.
        output_name: name of the output signal, e.g. ``"vx"``.
        fit_percent: free-run fit % of the model on its estimation data
            ((1 - NRMSE) x 100), or None if unknown.
        provenance: free-form record of where the model came from (channel
            names, sample rate in Hz, duration in s, seed, method, ...). Must
            be JSON-serialisable to be saved.
    """

    numerator: np.ndarray
    denominator: np.ndarray
    input_name: str
    output_name: str
    fit_percent: float | None = None
    provenance: dict = field(default_factory=dict)

    def __post_init__(self):
        numerator = _trim_leading_zeros(_as_coefficients(self.numerator, "numerator"))
        denominator = _trim_leading_zeros(_as_coefficients(self.denominator, "denominator"))
        if denominator[0] == 0.0:
            raise ValueError("denominator must not be identically zero")
        if numerator.size > denominator.size:
            raise ValueError(
                "transfer function must be proper: expected numerator degree <= "
                f"denominator degree {denominator.size - 1}; received numerator degree "
                f"{numerator.size - 1}")
        leading = denominator[0]
        self.numerator = numerator / leading
        self.denominator = denominator / leading
        if self.fit_percent is not None:
            self.fit_percent = float(self.fit_percent)
        self.provenance = dict(self.provenance)

    # ----- structure -------------------------------------------------------
    @property
    def num_poles(self) -> int:
        """Number of poles (denominator degree)."""
        return self.denominator.size - 1

    @property
    def num_zeros(self) -> int:
        """Number of finite zeros (numerator degree; 0 for a zero numerator)."""
        if np.all(self.numerator == 0.0):
            return 0
        return self.numerator.size - 1

    @property
    def poles(self) -> np.ndarray:
        """Poles in rad/s (complex array, sorted by increasing magnitude)."""
        return _sorted_roots(self.denominator)

    @property
    def zeros(self) -> np.ndarray:
        """Finite zeros in rad/s (complex array, sorted by increasing magnitude)."""
        if self.num_zeros == 0:
            return np.zeros(0, dtype=complex)
        return _sorted_roots(self.numerator)

    @property
    def dc_gain(self) -> float:
        """Steady-state gain G(0) (output units per input unit); inf for a pole at 0."""
        if self.denominator[-1] == 0.0:
            return math.inf if self.numerator[-1] != 0.0 else math.nan
        return float(self.numerator[-1] / self.denominator[-1])

    @property
    def is_stable(self) -> bool:
        """True if every pole lies strictly in the open left half plane."""
        return bool(np.all(self.poles.real < 0.0))

    @property
    def is_minimum_phase(self) -> bool:
        """True if every finite zero lies strictly in the open left half plane."""
        return bool(np.all(self.zeros.real < 0.0))

    @property
    def is_strictly_proper(self) -> bool:
        """True if the numerator degree is below the denominator degree (D = 0)."""
        return self.num_zeros < self.num_poles or np.all(self.numerator == 0.0)

    # ----- evaluation ------------------------------------------------------
    def frequency_response(self, frequencies_rad_per_s) -> np.ndarray:
        """Complex G(j w) at the given angular frequencies (rad/s)."""
        w = np.asarray(frequencies_rad_per_s, dtype=float)
        s = 1j * w
        return np.polyval(self.numerator, s) / np.polyval(self.denominator, s)

    # ----- conversions -----------------------------------------------------
    def to_state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Control (controller) canonical form A, B, C, D of G(s).

        A is the companion matrix with -a_1 ... -a_n on its first row and ones
        on its sub-diagonal; B = e_1; C carries the numerator (scipy.signal's
        ``tf2ss`` convention). Shapes: (n, n), (n, 1), (1, n), (1, 1).
        """
        if self.num_poles == 0:
            return (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)),
                    np.array([[self.numerator[-1]]]))
        A, B, C, D = scipy.signal.tf2ss(self.numerator, self.denominator)
        return (np.atleast_2d(A).astype(float), np.atleast_2d(B).astype(float),
                np.atleast_2d(C).astype(float), np.atleast_2d(D).astype(float))

    def discretize(self, time_period: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Zero-order-hold discretisation (Ad, Bd, Cd, Dd) at ``time_period`` s."""
        return _zoh(*self.to_state_space(), time_period)

    def to_linear_system(self, time_period: float = 0.0) -> LinearSystem:
        """A Drake LinearSystem; continuous if time_period == 0, else ZOH at that period (s)."""
        return _make_linear_system(self.to_state_space(), time_period)

    def to_scipy(self) -> scipy.signal.TransferFunction:
        """The model as a continuous-time ``scipy.signal.TransferFunction``."""
        return scipy.signal.TransferFunction(self.numerator, self.denominator)

    def to_dict(self) -> dict:
        """A JSON-serialisable dictionary; :meth:`from_dict` inverts it exactly."""
        return {
            "input_name": self.input_name,
            "output_name": self.output_name,
            "numerator": [float(c) for c in self.numerator],
            "denominator": [float(c) for c in self.denominator],
            "fit_percent": self.fit_percent,
            "provenance": json_value(self.provenance),
            # Derived figures, for a human reading the file; ignored on load.
            "summary": {
                "num_poles": self.num_poles,
                "num_zeros": self.num_zeros,
                "poles": complex_list(self.poles),
                "zeros": complex_list(self.zeros),
                "dc_gain": json_value(self.dc_gain),
                "is_stable": self.is_stable,
                "is_minimum_phase": self.is_minimum_phase,
            },
        }

    @classmethod
    def from_dict(cls, d: dict) -> "IdentifiedTransferFunction":
        """Rebuild a model from :meth:`to_dict` output (extra keys are ignored)."""
        required = ("input_name", "output_name", "numerator", "denominator")
        missing = [key for key in required if key not in d]
        if missing:
            raise ModelFormatError(
                f"transfer-function entry is missing keys {missing}; expected at least "
                f"{list(required)}; received keys {sorted(d)}")
        return cls(numerator=np.asarray(d["numerator"], dtype=float),
                   denominator=np.asarray(d["denominator"], dtype=float),
                   input_name=str(d["input_name"]), output_name=str(d["output_name"]),
                   fit_percent=d.get("fit_percent"), provenance=dict(d.get("provenance") or {}))

    def __str__(self) -> str:
        return (f"{self.output_name}/{self.input_name}: "
                f"({_poly_str(self.numerator)}) / ({_poly_str(self.denominator)})")


@dataclasses.dataclass
class IdentifiedMimoModel:
    """Block-diagonal stack of SISO channels: input i drives output i only.

    With each channel in control canonical form (A_i, B_i, C_i, D_i), the
    stacked model is x = [x_1; ...; x_k], A = blkdiag(A_i), etc. (the paper's
    linear surrogate, 4 inputs and 4 outputs for Cassie).
    """

    channels: list[IdentifiedTransferFunction]

    def __post_init__(self):
        self.channels = list(self.channels)
        if not self.channels:
            raise ValueError("an IdentifiedMimoModel needs at least one channel; received none")
        for index, channel in enumerate(self.channels):
            if not isinstance(channel, IdentifiedTransferFunction):
                raise TypeError(f"channel {index}: expected IdentifiedTransferFunction; "
                                f"received {type(channel).__name__}")
        for names, what in ((self.input_names, "input"), (self.output_names, "output")):
            duplicates = sorted({n for n in names if names.count(n) > 1})
            if duplicates:
                raise ValueError(f"{what} names must be unique; duplicated: {duplicates}")

    @property
    def input_names(self) -> list[str]:
        """Input names, in port order."""
        return [c.input_name for c in self.channels]

    @property
    def output_names(self) -> list[str]:
        """Output names, in port order."""
        return [c.output_name for c in self.channels]

    @property
    def num_inputs(self) -> int:
        return len(self.channels)

    @property
    def num_outputs(self) -> int:
        return len(self.channels)

    @property
    def num_states(self) -> int:
        """Total state dimension (sum of channel pole counts)."""
        return sum(c.num_poles for c in self.channels)

    @property
    def state_slices(self) -> list[slice]:
        """For each channel, the slice of the stacked state vector it owns."""
        slices, start = [], 0
        for channel in self.channels:
            slices.append(slice(start, start + channel.num_poles))
            start += channel.num_poles
        return slices

    def channel(self, output_name: str) -> IdentifiedTransferFunction:
        """The channel whose output is ``output_name``."""
        for channel in self.channels:
            if channel.output_name == output_name:
                return channel
        raise KeyError(f"output '{output_name}' not found. Valid names are: {self.output_names}")

    @property
    def dc_gain(self) -> np.ndarray:
        """Diagonal steady-state gain matrix (num_outputs x num_inputs)."""
        return np.diag([c.dc_gain for c in self.channels])

    @property
    def is_stable(self) -> bool:
        return all(c.is_stable for c in self.channels)

    def to_state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Block-diagonal continuous-time (A, B, C, D) of the stacked channels."""
        blocks = [c.to_state_space() for c in self.channels]
        A = scipy.linalg.block_diag(*[b[0] for b in blocks]) if self.num_states else np.zeros((0, 0))
        B = np.zeros((self.num_states, self.num_inputs))
        C = np.zeros((self.num_outputs, self.num_states))
        D = np.zeros((self.num_outputs, self.num_inputs))
        for index, (block, rows) in enumerate(zip(blocks, self.state_slices)):
            B[rows, index] = block[1][:, 0]
            C[index, rows] = block[2][0, :]
            D[index, index] = block[3][0, 0]
        A = np.asarray(A, dtype=float).reshape(self.num_states, self.num_states)
        return A, B, C, D

    def discretize(self, time_period: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Zero-order-hold (Ad, Bd, Cd, Dd) at ``time_period`` seconds (scipy cont2discrete)."""
        return _zoh(*self.to_state_space(), time_period)

    def to_linear_system(self, time_period: float = 0.0) -> LinearSystem:
        """A Drake LinearSystem; continuous if time_period == 0, else ZOH at that period (s)."""
        return _make_linear_system(self.to_state_space(), time_period)

    @property
    def output_offsets(self) -> np.ndarray:
        """(num_outputs,) constant c of y = G(s) u + c per channel (output units).

        The fit estimates it with the transfer function
        (``provenance["output_offset"]``; 0 for a channel that records none,
        e.g. the paper's published models).
        """
        return np.array([float(c.provenance.get("output_offset") or 0.0) for c in self.channels])

    def to_affine_system(self, time_period: float = 0.0) -> AffineSystem:
        """A Drake AffineSystem y = C x + D u + output_offsets (continuous or ZOH, as
        :meth:`to_linear_system`): the model as fitted and scored."""
        linear = self.to_linear_system(time_period)
        return AffineSystem(A=linear.A(), B=linear.B(), f0=np.zeros(self.num_states),
                            C=linear.C(), D=linear.D(), y0=self.output_offsets,
                            time_period=float(time_period))

    def to_dict(self) -> dict:
        """JSON-serialisable dictionary of the model (see :meth:`save_json`)."""
        return {"format": MODEL_FILE_FORMAT, "version": MODEL_FILE_VERSION,
                "input_names": self.input_names, "output_names": self.output_names,
                "channels": [c.to_dict() for c in self.channels]}

    @classmethod
    def from_dict(cls, d: dict, *, source: str = "dictionary") -> "IdentifiedMimoModel":
        """Rebuild a model from :meth:`to_dict` output."""
        if d.get("format") != MODEL_FILE_FORMAT:
            raise ModelFormatError(f"{source}: expected format '{MODEL_FILE_FORMAT}'; "
                                   f"received {d.get('format')!r}")
        if d.get("version") != MODEL_FILE_VERSION:
            raise ModelFormatError(f"{source}: expected version {MODEL_FILE_VERSION}; "
                                   f"received {d.get('version')!r}")
        if not isinstance(d.get("channels"), list):
            raise ModelFormatError(f"{source}: expected a list under 'channels'")
        return cls([IdentifiedTransferFunction.from_dict(c) for c in d["channels"]])

    def save_json(self, path) -> Path:
        """Write the model to ``path`` as indented JSON; returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_dict(), indent=2) + "\n")
        return path

    @classmethod
    def load_json(cls, path) -> "IdentifiedMimoModel":
        """Read a model written by :meth:`save_json`."""
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except json.JSONDecodeError as error:
            raise ModelFormatError(f"{path}: not valid JSON ({error})") from error
        return cls.from_dict(data, source=str(path))


def load_paper_cnn_model() -> IdentifiedMimoModel:
    """The paper's four identified CNN-policy channels (vx, vy, z, yaw_rate).

    Inputs [vx_desired, vy_desired, z_desired, yaw_rate_desired] in
    (m/s, m/s, m, rad/s); outputs [vx, vy, z, yaw_rate] in the same units.
    Read from ``models/identified/paper_cnn_policy.json``.
    """
    return IdentifiedMimoModel.load_json(PAPER_CNN_MODEL_FILE)


# ----- helpers ---------------------------------------------------------------
def _sorted_roots(coefficients: np.ndarray) -> np.ndarray:
    roots = np.roots(coefficients).astype(complex)
    order = np.lexsort((roots.imag, roots.real, np.abs(roots)))
    return roots[order]


def _zoh(A, B, C, D, time_period: float):
    if not (np.isfinite(time_period) and time_period > 0.0):
        raise ValueError(f"time_period must be a positive number of seconds; received {time_period}")
    if A.shape[0] == 0:
        return A.copy(), B.copy(), C.copy(), D.copy()
    Ad, Bd, Cd, Dd, _ = scipy.signal.cont2discrete((A, B, C, D), time_period, method="zoh")
    return Ad, Bd, Cd, Dd


def _make_linear_system(state_space, time_period: float) -> LinearSystem:
    if time_period < 0.0 or not np.isfinite(time_period):
        raise ValueError(f"time_period must be >= 0 s (0 = continuous); received {time_period}")
    A, B, C, D = _zoh(*state_space, time_period) if time_period > 0.0 else state_space
    return LinearSystem(A=A, B=B, C=C, D=D, time_period=float(time_period))


def _poly_str(coefficients: np.ndarray) -> str:
    degree = coefficients.size - 1
    terms = []
    for power, c in zip(range(degree, -1, -1), coefficients):
        if c == 0.0 and degree > 0:
            continue
        variable = "" if power == 0 else ("s" if power == 1 else f"s^{power}")
        terms.append(f"{c:.4g} {variable}".strip())
    return " + ".join(terms).replace("+ -", "- ")
