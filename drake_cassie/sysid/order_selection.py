"""Choose the number of poles and zeros: the simplest structure that fits about as well as the best.

The paper's rule (Li et al., RSS 2022, Sec. IV): search the structure, keep
the fewest poles and zeros that preserve accuracy, and look at the Hankel
singular values of the fitted system. Here: fit every candidate with
``min_poles <= poles <= max_poles`` and ``0 <= zeros <= poles - 1``; the best
candidate has the highest free-run fit %; the chosen one is the first, in
order of (poles, zeros), whose fit is within ``tolerance_percent`` points of
the best. Hankel singular values are reported for each stable candidate (a
small trailing value says a state barely matters); unstable candidates are
kept but flagged, and their HSVs are NaN (they are undefined). By default
only stable, well-damped candidates can be best or chosen (see
:func:`select_order`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg

from drake_cassie.sysid.errors import (FitFailedError, InsufficientDataError, check_signal,
                                       check_timepts)
from drake_cassie.sysid.fitting import FitDiagnostics, fit_transfer_function
from drake_cassie.sysid.model import IdentifiedTransferFunction

DEFAULT_ORDER_TOLERANCE_PERCENT = 0.5
"""A candidate within this many fit-% points of the best counts as adequate."""

DEFAULT_MIN_DAMPING_RATIO = 0.05
"""Poles less damped than this disqualify a candidate from being chosen (see select_order)."""


@dataclasses.dataclass
class OrderCandidate:
    """One fitted structure in the search."""

    num_poles: int
    num_zeros: int
    fit_percent: float
    hankel_singular_values: np.ndarray
    is_stable: bool
    is_minimum_phase: bool
    model: IdentifiedTransferFunction | None = dataclasses.field(default=None, repr=False)
    diagnostics: FitDiagnostics | None = dataclasses.field(default=None, repr=False)
    error: str | None = None

    @property
    def structure(self) -> tuple[int, int]:
        """(num_poles, num_zeros)."""
        return (self.num_poles, self.num_zeros)


@dataclasses.dataclass
class OrderSelection:
    """Result of :func:`select_order`: every candidate, the best and the chosen one."""

    candidates: list[OrderCandidate]
    best: OrderCandidate
    chosen: OrderCandidate
    tolerance_percent: float
    min_damping_ratio: float | None = None   # None: unstable / undamped candidates were eligible

    def table(self) -> str:
        """The search as a fixed-width text table (fit %, HSVs, flags; '*' = chosen)."""
        lines = [f"{'poles':>5} {'zeros':>5} {'fit %':>9}  {'flags':<14} Hankel singular values"]
        for candidate in self.candidates:
            flags = []
            if candidate.error:
                flags.append("failed")
            elif not candidate.is_stable:
                flags.append("UNSTABLE")
            elif (self.min_damping_ratio is not None and candidate.model is not None
                  and not _well_damped(candidate.model, self.min_damping_ratio)):
                flags.append("undamped")
            if candidate.model is not None and not candidate.is_minimum_phase:
                flags.append("nmp")
            marker = " *" if candidate is self.chosen else ("  best" if candidate is self.best else "")
            hsv = " ".join(f"{v:.3g}" for v in candidate.hankel_singular_values)
            lines.append(f"{candidate.num_poles:>5} {candidate.num_zeros:>5} "
                         f"{candidate.fit_percent:>9.3f}  {','.join(flags):<14} [{hsv}]{marker}")
        rule = ("" if self.min_damping_ratio is None else
                f" among stable fits with damping >= {self.min_damping_ratio:g}")
        lines.append(f"chosen: {self.chosen.num_poles} poles, {self.chosen.num_zeros} zeros "
                     f"(fewest within {self.tolerance_percent:g} points of the best{rule}, "
                     f"{self.best.fit_percent:.3f} %)")
        return "\n".join(lines)

    def to_rows(self) -> list[dict]:
        """The search as JSON-friendly rows."""
        return [{"num_poles": c.num_poles, "num_zeros": c.num_zeros,
                 "fit_percent": c.fit_percent, "is_stable": c.is_stable,
                 "is_minimum_phase": c.is_minimum_phase,
                 "hankel_singular_values": [float(v) for v in c.hankel_singular_values],
                 "chosen": c is self.chosen, "error": c.error} for c in self.candidates]


def hankel_singular_values(model: IdentifiedTransferFunction) -> np.ndarray:
    """Hankel singular values of a stable continuous-time model, largest first.

    sqrt(eig(Wc Wo)) with the controllability and observability Gramians from
    ``scipy.linalg.solve_continuous_lyapunov`` (python-control's ``hsvd``,
    not a core dependency, returns the same quantity). Returns NaNs (one per
    pole) for a model that is not asymptotically stable: the Gramians do not
    exist.
    """
    if model.num_poles == 0:
        return np.zeros(0)
    if not model.is_stable:
        return np.full(model.num_poles, np.nan)
    A, B, C, _ = model.to_state_space()
    # Diagonal scaling improves the conditioning of companion matrices.
    _, T = scipy.linalg.matrix_balance(A, permute=False)
    T_inv = np.linalg.inv(T)
    A, B, C = T_inv @ A @ T, T_inv @ B, C @ T
    controllability = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
    observability = scipy.linalg.solve_continuous_lyapunov(A.T, -C.T @ C)
    values = np.sqrt(np.abs(np.linalg.eigvals(controllability @ observability)))
    return np.sort(values)[::-1]


def select_order(timepts, inputs, outputs, *, max_poles: int = 5, min_poles: int = 1,
                 tolerance_percent: float = DEFAULT_ORDER_TOLERANCE_PERCENT,
                 require_stable: bool = True,
                 min_damping_ratio: float = DEFAULT_MIN_DAMPING_RATIO,
                 **fit_options) -> OrderSelection:
    """Fit every structure up to ``max_poles`` and apply the simplest-adequate rule.

    Args:
        timepts, inputs, outputs: the record (see :func:`fit_transfer_function`).
        max_poles, min_poles: range of pole counts searched (zeros 0 .. poles - 1).
        tolerance_percent: adequacy margin in fit-% points below the best.
        require_stable: only asymptotically stable candidates whose poles all
            have damping ratio >= ``min_damping_ratio`` can be best or chosen.
            Fitting itself is unconstrained; this only guards the choice
            against models that spend a nearly undamped pole pair on an
            output oscillation the input does not cause (e.g. stepping),
            which can beat the true structure in free-run fit. Such
            candidates stay in the table, flagged.
        min_damping_ratio: see ``require_stable``.
        **fit_options: passed to :func:`fit_transfer_function` (e.g.
            ``fit_sample_rate_hz``, ``input_name``, ``output_name``).

    Each structure is fitted from the default start; if that fits worse
    than the best lower-order structure it nests (up to a fast pole), it is
    refitted starting from that model with a fast pole added, and the
    better fit is kept.

    Returns:
        An :class:`OrderSelection`; ``chosen.model`` is the model to use.
    """
    if not 1 <= min_poles <= max_poles:
        raise ValueError(f"need 1 <= min_poles <= max_poles; received {min_poles}, {max_poles}")
    if tolerance_percent < 0.0:
        raise ValueError(f"tolerance_percent must be >= 0; received {tolerance_percent}")
    # Bad data is the caller's problem, reported once; a structure the data
    # cannot support is one failed candidate.
    timepts, _ = check_timepts(timepts)
    inputs = check_signal(inputs, "inputs", length=timepts.size)
    outputs = check_signal(outputs, "outputs", length=timepts.size)

    def eligible(candidate: OrderCandidate) -> bool:
        if not np.isfinite(candidate.fit_percent) or candidate.model is None:
            return False
        return not require_stable or (candidate.is_stable and _well_damped(candidate.model,
                                                                           min_damping_ratio))

    def attempt(num_poles, num_zeros, initial_model=None):
        try:
            model, diagnostics = fit_transfer_function(
                timepts, inputs, outputs, num_poles, num_zeros,
                initial_model=initial_model, **fit_options)
        except (FitFailedError, InsufficientDataError, np.linalg.LinAlgError) as error:
            return OrderCandidate(num_poles, num_zeros, -np.inf, np.full(num_poles, np.nan),
                                  False, False, error=str(error))
        return OrderCandidate(num_poles, num_zeros, diagnostics.fit_percent,
                              hankel_singular_values(model), model.is_stable,
                              model.is_minimum_phase, model, diagnostics)

    candidates: list[OrderCandidate] = []
    for num_poles in range(min_poles, max_poles + 1):
        for num_zeros in range(0, num_poles):
            candidate = attempt(num_poles, num_zeros)
            nested = [c for c in candidates if c.num_poles == num_poles - 1
                      and c.num_zeros <= num_zeros and eligible(c)]
            if nested:
                parent = max(nested, key=lambda c: c.fit_percent)
                if not eligible(candidate) or candidate.fit_percent < parent.fit_percent:
                    retry = attempt(num_poles, num_zeros, parent.model)
                    if (eligible(retry), retry.fit_percent) > (eligible(candidate),
                                                                candidate.fit_percent):
                        candidate = retry
            candidates.append(candidate)
    pool = [c for c in candidates if eligible(c)]
    if not pool:
        raise RuntimeError("no candidate structure gave an eligible fit (finite"
                           + (", stable, well damped" if require_stable else "")
                           + "); see the candidates' flags and errors")
    best = max(pool, key=lambda c: c.fit_percent)
    adequate = [c for c in pool if c.fit_percent >= best.fit_percent - tolerance_percent]
    chosen = min(adequate, key=lambda c: (c.num_poles, c.num_zeros))
    return OrderSelection(candidates=candidates, best=best, chosen=chosen,
                          tolerance_percent=float(tolerance_percent),
                          min_damping_ratio=min_damping_ratio if require_stable else None)


def _well_damped(model: IdentifiedTransferFunction, min_damping_ratio: float) -> bool:
    # Damping -Re(p) / |p| as in analysis.summarize_model (no scipy / Drake routine).
    poles = model.poles
    magnitude = np.abs(poles)
    damping = np.where(magnitude > 0.0, -poles.real / np.where(magnitude > 0.0, magnitude, 1.0), 1.0)
    return bool(np.all(damping >= min_damping_ratio))
