"""Choose the number of poles and zeros: the simplest structure that fits about as well as the best.

The paper's rule (Li et al., RSS 2022, Sec. IV): search the structure, keep
the fewest poles and zeros that preserve accuracy, and look at the Hankel
singular values of the fitted system. Here: fit every candidate with
``min_poles <= poles <= max_poles`` and ``0 <= zeros <= poles - 1``; the best
candidate has the highest free-run fit %; the chosen one is the first, in
order of (poles, zeros), whose fit is within ``tolerance_percent`` points of
the best. Hankel singular values are reported for each stable candidate (a
small trailing value says a state barely matters); unstable candidates are
kept but flagged, and their HSVs are NaN (they are undefined).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg

from drake_cassie.sysid.errors import InsufficientDataError
from drake_cassie.sysid.fitting import FitDiagnostics, fit_transfer_function
from drake_cassie.sysid.model import IdentifiedTransferFunction

DEFAULT_ORDER_TOLERANCE_PERCENT = 0.5
"""A candidate within this many fit-% points of the best counts as adequate."""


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

    def table(self) -> str:
        """The search as a fixed-width text table (fit %, HSVs, flags; '*' = chosen)."""
        lines = [f"{'poles':>5} {'zeros':>5} {'fit %':>9}  {'flags':<14} Hankel singular values"]
        for candidate in self.candidates:
            flags = []
            if candidate.error:
                flags.append("failed")
            elif not candidate.is_stable:
                flags.append("UNSTABLE")
            if candidate.model is not None and not candidate.is_minimum_phase:
                flags.append("nmp")
            marker = " *" if candidate is self.chosen else ("  best" if candidate is self.best else "")
            hsv = " ".join(f"{v:.3g}" for v in candidate.hankel_singular_values)
            lines.append(f"{candidate.num_poles:>5} {candidate.num_zeros:>5} "
                         f"{candidate.fit_percent:>9.3f}  {','.join(flags):<14} [{hsv}]{marker}")
        lines.append(f"chosen: {self.chosen.num_poles} poles, {self.chosen.num_zeros} zeros "
                     f"(fewest within {self.tolerance_percent:g} points of the best, "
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
    ``scipy.linalg.solve_continuous_lyapunov``. Returns NaNs (one per pole)
    for a model that is not asymptotically stable: the Gramians do not exist.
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
                 **fit_options) -> OrderSelection:
    """Fit every structure up to ``max_poles`` and apply the simplest-adequate rule.

    Args:
        timepts, inputs, outputs: the record (see :func:`fit_transfer_function`).
        max_poles, min_poles: range of pole counts searched (zeros 0 .. poles - 1).
        tolerance_percent: adequacy margin in fit-% points below the best.
        **fit_options: passed to :func:`fit_transfer_function` (e.g.
            ``fit_sample_rate_hz``, ``input_name``, ``output_name``).

    Returns:
        An :class:`OrderSelection`; ``chosen.model`` is the model to use.
    """
    if not 1 <= min_poles <= max_poles:
        raise ValueError(f"need 1 <= min_poles <= max_poles; received {min_poles}, {max_poles}")
    if tolerance_percent < 0.0:
        raise ValueError(f"tolerance_percent must be >= 0; received {tolerance_percent}")
    candidates: list[OrderCandidate] = []
    for num_poles in range(min_poles, max_poles + 1):
        for num_zeros in range(0, num_poles):
            try:
                model, diagnostics = fit_transfer_function(timepts, inputs, outputs, num_poles,
                                                           num_zeros, **fit_options)
            except InsufficientDataError:
                raise
            except (ValueError, np.linalg.LinAlgError) as error:
                candidates.append(OrderCandidate(num_poles, num_zeros, -np.inf,
                                                 np.full(num_poles, np.nan), False, False,
                                                 error=str(error)))
                continue
            candidates.append(OrderCandidate(
                num_poles, num_zeros, diagnostics.fit_percent, hankel_singular_values(model),
                model.is_stable, model.is_minimum_phase, model, diagnostics))
    scored = [c for c in candidates if np.isfinite(c.fit_percent)]
    if not scored:
        raise RuntimeError("every candidate structure failed to fit; see the candidates' errors")
    best = max(scored, key=lambda c: c.fit_percent)
    adequate = [c for c in scored if c.fit_percent >= best.fit_percent - tolerance_percent]
    chosen = min(adequate, key=lambda c: (c.num_poles, c.num_zeros))
    return OrderSelection(candidates=candidates, best=best, chosen=chosen,
                          tolerance_percent=float(tolerance_percent))
