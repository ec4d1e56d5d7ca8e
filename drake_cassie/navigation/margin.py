"""A DCBF obstacle margin measured from the planner model's drift, not guessed.

The MPC predicts the walker over its horizon (N steps of ``time_step``)
from the Kalman estimate. How far the walker really ends up from that
prediction, step by step, is measured on logged closed-loop runs: at every
planner update t0 of a run, the planner's prediction model is rolled out
from the logged estimate [model state, filtered command, yaw] and pose at
t0 under the commands the planner actually sent, and compared with the
walker's logged positions at t0 + k time_step, k = 1..N:

    drift_k = |p_predicted(t0 + k dt) - p_walker(t0 + k dt)|     (m)
    excess_k = z_walker(t0 + k dt) - z_predicted(t0 + k dt)      (m, pelvis height)

:func:`measured_margin` turns the drift set into a per-step obstacle margin
(default: the 99th percentile at each step, made non-decreasing in k; or
the one-step-ahead percentile at every step), used
by the DCBF in place of the fixed ``safety_buffer``
(``MpcDcbfConfig.step_margins``); :func:`measured_height_margin` turns the
height excess (the stride's sway above the predicted height, and the model's
error) into the arch height margin (``MpcDcbfConfig.arch_height_margin``).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from drake_cassie.navigation.mpc_dcbf import PredictionModel


@dataclasses.dataclass
class DriftStatistics:
    """Drift of the prediction from the walker per horizon step (m).

    Attributes:
        time_step: plan step (s).
        drifts: (num_windows, N) drift at steps k = 1..N.
        sources: where the windows came from (file names).
    """

    time_step: float
    drifts: np.ndarray
    sources: list[str] = dataclasses.field(default_factory=list)
    height_excess: np.ndarray | None = None  # (num_windows, N) m, walked minus predicted z

    @property
    def horizon_steps(self) -> int:
        return self.drifts.shape[1]

    def percentile(self, q: float) -> np.ndarray:
        """(N,) the q-th percentile of the drift at each step (m)."""
        return np.percentile(self.drifts, q, axis=0)

    def summary(self) -> dict:
        """Mean, 95th, 99th percentile and max per step (m), JSON-ready."""
        return {"time_step_s": self.time_step, "num_windows": int(self.drifts.shape[0]),
                "horizon_s": [round((k + 1) * self.time_step, 3)
                              for k in range(self.horizon_steps)],
                "mean_m": self.drifts.mean(axis=0).round(4).tolist(),
                "p95_m": self.percentile(95).round(4).tolist(),
                "p99_m": self.percentile(99).round(4).tolist(),
                "max_m": self.drifts.max(axis=0).round(4).tolist(),
                **self._height_summary(), "sources": self.sources}

    def _height_summary(self) -> dict:
        if self.height_excess is None:
            return {}
        excess = self.height_excess
        return {"height_excess_mean_m": excess.mean(axis=0).round(4).tolist(),
                "height_excess_p99_m": np.percentile(excess, 99, axis=0).round(4).tolist(),
                "height_excess_max_m": excess.max(axis=0).round(4).tolist()}


def _window_errors(prediction: PredictionModel, logs: dict, *, horizon_steps: int,
                   stride_steps: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """(drift, height excess), each (num_windows, N), of one run's logs (see
    :func:`window_drifts`); the excess is NaN where the logs hold no outputs."""
    time = np.asarray(logs["time"], dtype=float)
    dt = prediction.time_step
    required = ("pose_world", "estimated_state", "filtered_command", "command")
    missing = [name for name in required if name not in logs]
    if missing:
        raise KeyError(f"logs lack {missing}; they have {sorted(logs)}")
    empty = np.zeros((0, horizon_steps))
    if time.size < 2:
        return empty, empty
    outputs = next((name for name in ("true_outputs", "measured_outputs") if name in logs), None)

    def at(name, t):
        index = int(np.clip(np.searchsorted(time, t + 1e-9, side="right") - 1, 0, time.size - 1))
        return np.asarray(logs[name][index], dtype=float)

    drifts, excess = [], []
    starts = np.arange(0.0, time[-1] - horizon_steps * dt + 1e-9, stride_steps * dt)
    for t0 in starts:
        pose = at("pose_world", t0)
        s0 = prediction.initial_state(at("estimated_state", t0), at("filtered_command", t0),
                                      pose[2])
        # The planner's command is held between updates; it takes effect at t0 + k dt.
        inputs = np.array([at("command", t0 + k * dt + 1e-6) for k in range(horizon_steps)])
        states, predicted = prediction.rollout(s0, pose[:2], inputs)
        steps = [t0 + (k + 1) * dt for k in range(horizon_steps)]
        walked = np.array([at("pose_world", t)[:2] for t in steps])
        heights = (np.array([at(outputs, t)[2] for t in steps]) if outputs is not None
                   else np.full(horizon_steps, np.nan))
        drifts.append(np.linalg.norm(predicted[1:] - walked, axis=1))
        excess.append(heights - prediction.outputs(states[1:])[:, 2])
    return (np.array(drifts).reshape(-1, horizon_steps),
            np.array(excess).reshape(-1, horizon_steps))


def window_drifts(prediction: PredictionModel, logs: dict, *, horizon_steps: int,
                  stride_steps: int = 1) -> np.ndarray:
    """(num_windows, N) drift of ``prediction`` from one run's logs (see module docstring).

    ``logs`` holds "time" (s), "pose_world" [x, y, yaw], "estimated_state"
    (model states), "filtered_command" and "command" per sample. Windows
    start at every ``stride_steps``-th planner update with N steps ahead.
    """
    return _window_errors(prediction, logs, horizon_steps=horizon_steps,
                          stride_steps=stride_steps)[0]


def window_height_excess(prediction: PredictionModel, logs: dict, *, horizon_steps: int,
                         stride_steps: int = 1) -> np.ndarray:
    """(num_windows, N) walked minus predicted pelvis height (m), same windows as
    :func:`window_drifts`; the walked height is the logged ``true_outputs`` (else
    ``measured_outputs``) z."""
    return _window_errors(prediction, logs, horizon_steps=horizon_steps,
                          stride_steps=stride_steps)[1]


def drift_statistics(prediction: PredictionModel, log_files, *, horizon_steps: int,
                     stride_steps: int = 1) -> DriftStatistics:
    """Pool :func:`window_drifts` (and the height excess) over the ``.npz`` logs of runs."""
    parts, heights, sources = [], [], []
    for log_file in log_files:
        with np.load(log_file) as data:
            logs = {name: data[name] for name in data.files}
        drifts, excess = _window_errors(prediction, logs, horizon_steps=horizon_steps,
                                        stride_steps=stride_steps)
        parts.append(drifts)
        heights.append(excess)
        sources.append(str(log_file))
    if not parts or sum(p.shape[0] for p in parts) == 0:
        raise ValueError("no drift windows: the logs are missing or shorter than the horizon")
    excess = np.concatenate(heights)
    return DriftStatistics(prediction.time_step, np.concatenate(parts), sources,
                           None if np.any(np.isnan(excess)) else excess)


MARGIN_SHAPES = ("growing", "one_step")


def measured_margin(drifts: np.ndarray, percentile: float = 99.0,
                    shape: str = "growing") -> np.ndarray:
    """(N,) per-step obstacle margin (m) from a drift set (num_windows, N).

    ``"growing"``: the drift percentile at each step k, made non-decreasing
    (covers ``percentile`` per cent of the open-loop drift over the whole
    horizon). ``"one_step"``: the percentile of the drift one step ahead at
    every step -- the error the receding horizon meets between two planner
    updates, since every update replans from the measured pose.
    """
    drifts = np.asarray(drifts, dtype=float)
    if drifts.ndim != 2 or drifts.shape[0] == 0:
        raise ValueError(f"drifts must be (num_windows >= 1, N); received {drifts.shape}")
    if not 0.0 < percentile <= 100.0:
        raise ValueError(f"percentile must be in (0, 100]; received {percentile}")
    per_step = np.percentile(drifts, percentile, axis=0)
    if shape == "growing":
        return np.maximum.accumulate(per_step)
    if shape == "one_step":
        return np.full(drifts.shape[1], per_step[0])
    raise ValueError(f"Unknown margin shape '{shape}'. Valid shapes are: {list(MARGIN_SHAPES)}")


def measured_height_margin(height_excess: np.ndarray, percentile: float = 99.0) -> float:
    """Arch height margin (m): the largest per-step ``percentile`` of the walked pelvis
    height above the predicted one (num_windows, N), at least 0."""
    excess = np.asarray(height_excess, dtype=float)
    if excess.ndim != 2 or excess.shape[0] == 0:
        raise ValueError(f"height_excess must be (num_windows >= 1, N); received {excess.shape}")
    if not 0.0 < percentile <= 100.0:
        raise ValueError(f"percentile must be in (0, 100]; received {percentile}")
    return max(0.0, float(np.percentile(excess, percentile, axis=0).max()))


def save_margin(filename: Path, statistics: DriftStatistics, percentile: float,
                provenance: dict, shape: str = "growing") -> np.ndarray:
    """Write the drift summary, the margin and (with heights logged) the arch height margin
    to ``filename`` (JSON); returns the margin."""
    margin = measured_margin(statistics.drifts, percentile, shape)
    data = {"format": "drake_cassie.navigation_margin", "version": 1,
            "percentile": percentile, "shape": shape, "margin_m": margin.round(4).tolist(),
            "height_margin_m": (None if statistics.height_excess is None else round(
                measured_height_margin(statistics.height_excess, percentile), 4)),
            "drift": statistics.summary(), "provenance": provenance}
    filename = Path(filename)
    filename.parent.mkdir(parents=True, exist_ok=True)
    filename.write_text(json.dumps(data, indent=1) + "\n")
    return margin


def load_margin(filename: Path, horizon_steps: int) -> np.ndarray:
    """The per-step margin of a file written by :func:`save_margin`, checked against N."""
    filename = Path(filename)
    if not filename.is_file():
        raise FileNotFoundError(f"margin file '{filename}' does not exist")
    try:
        data = json.loads(filename.read_text())
        margin = np.asarray(data["margin_m"], dtype=float)
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as error:
        raise ValueError(f"margin file '{filename}' does not parse: {error}") from error
    if margin.shape != (horizon_steps,) or not np.all(np.isfinite(margin)) or \
            np.any(margin < 0.0):
        raise ValueError(f"margin file '{filename}': expected {horizon_steps} finite margins "
                         f">= 0 m; received {margin.tolist()}")
    return margin


def load_height_margin(filename: Path) -> float | None:
    """The arch height margin (m) of a file written by :func:`save_margin` (None if the
    file records none)."""
    filename = Path(filename)
    if not filename.is_file():
        raise FileNotFoundError(f"margin file '{filename}' does not exist")
    try:
        value = json.loads(filename.read_text()).get("height_margin_m")
    except (json.JSONDecodeError, AttributeError) as error:
        raise ValueError(f"margin file '{filename}' does not parse: {error}") from error
    if value is None:
        return None
    if not (isinstance(value, (int, float)) and np.isfinite(value) and value >= 0.0):
        raise ValueError(f"margin file '{filename}': height_margin_m must be a finite value "
                         f">= 0 m; received {value!r}")
    return float(value)
