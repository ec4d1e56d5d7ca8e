"""Validate an identified surrogate against the Cassie closed loop it was identified from.

    drake-cassie compare --actor policy:models/policies/mlp_walking
        [--model models/identified/<checkpoint stem>.json] [--seed 100] [--duration 60]
        [--workers 2] [--results results/compare] [--output-dir diagrams/comparison]

The side-by-side diagram (:func:`drake_cassie.walkers.MakeSideBySideDiagram`:
one command source feeding Cassie under ``--actor`` and its surrogate) is
driven by **validation** commands that neither fitted the model nor trained
the policy: per command channel, one run of ``--duration`` s (lead-in at the
identification's nominal command, then random steps, random ramps and a
0 -> 0.5 Hz linear chirp, the band below the linearity cutoff), on that
channel only, the others held at nominal -- as identification excites them,
so the per-channel SISO models apply. Levels span the identification's
amplitude ranges about its nominal command, clipped to the actor's command
box. The random draws come from ``numpy.random.default_rng([seed, channel,
VALIDATION_SEED_STREAM])``; identification draws from ``[seed, channel]``
and policy training from ``[seed, iteration, rollout]`` with its own
command shapes, and ``--seed`` must differ from the seeds the model file
and the policy sidecar record (refused otherwise).

Reported per channel (on the excited channel's own run, from
``FIT_START`` s to the end, or to the fall for a run that falls):

* fit % of the surrogate against Cassie, free run and after a 5 Hz
  zero-phase low-pass of Cassie's output (the paper's scoring), and on the
  chirp segment alone, next to the fit % the model file records (free run
  on the identification record). The surrogate includes the model's output
  offsets (the constant the fit estimated and identification scores with);
  ``fit_percent_without_offset`` in the JSON scores it with them removed.
* drift of the surrogate from Cassie in planar position (m) and yaw (rad)
  after 2 s windows started every 0.25 s, each from Cassie's state: the
  surrogate's pose [x, y, yaw] is set to Cassie's pose at the window start
  and its linear state to the steady-state Kalman filter's estimate x[k|k]
  from Cassie's measured outputs and the commands up to that instant (the
  filter and tuning the navigation planner uses,
  :func:`drake_cassie.navigation.state_estimator.steady_state_kalman_gain`,
  default ``KalmanFilterConfig`` noise levels at the log period). Choice:
  a steady state matched to the instantaneous output would take the
  stride's sway (vy, yaw rate oscillate at the step frequency) for a
  sustained velocity and extrapolate it for 2 s; the filter averages the
  sway as the planner's own estimate does, and keeps the dynamic state
  (e.g. mid-step-response) a steady state throws away. It is causal, so the
  figure is the drift a planner resetting from measurements would meet.
  Statistics: mean, 95th, 99th percentile, max of the end-of-window drift.
  The windows are replayed offline from the logged run (the model
  discretised at the log period, ZOH on the logged commands); the
  diagram's own surrogate runs free from t = 0 and gives the fit %.

The default costs 4 x ``--duration`` simulated seconds of Cassie (about
real time per core), spread over ``--workers`` processes.

Writes ``<output-dir>/<actor name>.json`` (figures and provenance),
``<actor name>_<channel>.png`` (overlays) and ``<actor name>_drift.png``;
raw runs go to ``<results>/<actor name>_<duration>s_seed<seed>/<channel>``
(``.npz`` + ``.json``), and a rerun skips finished runs.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

from drake_cassie import excitation_protocol, names, paths, records, walkers
from drake_cassie.experiments import identify
from drake_cassie.figures import save_figure_png
from drake_cassie.parallel import parallel_map
from drake_cassie.sysid import metrics
from drake_cassie.sysid.excitation import (ChannelExcitation, ChirpSpec, CompositeSchedule,
                                           multichannel_composite_excitation)
from drake_cassie.sysid.model import IdentifiedMimoModel

DEFAULT_ACTOR = paths.DEFAULT_POLICY_SPEC
DEFAULT_SEED = 100
DEFAULT_DURATION = 60.0  # s per channel run, lead-in included
VALIDATION_SEED_STREAM = 2802  # third entry of the validation seed sequence (issue 28, sec. 2)
CHIRP_END_FREQUENCY_HZ = 0.5  # Hz, below the identified linearity cutoff
SEGMENT_SHARES = (0.35, 0.35, 0.30)  # steps, ramps, chirp: shares of the post-lead-in time
LEAD_IN = excitation_protocol.LEAD_IN  # s at nominal before the excitation
FIT_START = identify.FIT_START  # s: scoring starts once walking has settled
LOG_PERIOD = identify.LOG_PERIOD  # s, the identification's log rate (200 Hz)
LOWPASS_CUTOFF_HZ = metrics.PAPER_LOWPASS_CUTOFF_HZ  # 5 Hz
DRIFT_WINDOW = 2.0  # s
DRIFT_STRIDE = 0.25  # s between window starts
DRIFT_PERCENTILES = (95.0, 99.0)


class CompareError(ValueError):
    """A comparison was requested with arguments that cannot be honoured."""


# ----- the validation command schedule ---------------------------------------

def validation_schedule(duration: float) -> CompositeSchedule:
    """Steps / ramps / 0 -> 0.5 Hz chirp over ``duration - LEAD_IN`` s (shares SEGMENT_SHARES)."""
    excited = duration - LEAD_IN
    if not excited > 0.0:
        raise CompareError(f"duration must exceed the {LEAD_IN} s lead-in; received {duration}")
    steps, ramps, chirp = (share * excited for share in SEGMENT_SHARES)
    return CompositeSchedule(step_duration=steps, ramp_duration=ramps, chirp_duration=chirp,
                             chirp_start_frequency_hz=0.0,
                             chirp_end_frequency_hz=CHIRP_END_FREQUENCY_HZ)


def validation_commands(channel: int, duration: float, seed: int,
                        command_box) -> tuple[np.ndarray, np.ndarray, ChirpSpec]:
    """Command times (K,) s, values (K, 4) and the chirp (in run time) of one channel's run.

    Lead-in at ``excitation_protocol.NOMINAL_COMMAND``, then the composite on channel
    ``channel`` over the identification's amplitude range, clipped to
    ``command_box`` (4, 2) [low, high] (m/s, m/s, m, rad/s).
    """
    if channel not in range(4):
        raise CompareError(f"channel must be 0..3 {list(names.COMMAND_CHANNELS)}; "
                           f"received {channel}")
    box = np.asarray(command_box, dtype=float)
    if box.shape != (4, 2):
        raise CompareError(f"command_box must be (4, 2) [low, high]; received {box.shape}")
    schedule = validation_schedule(duration)
    channels = [ChannelExcitation(name, float(nominal), tuple(span)) for name, nominal, span in
                zip(names.COMMAND_CHANNELS, excitation_protocol.NOMINAL_COMMAND, excitation_protocol.AMPLITUDE_RANGES)]
    excitation = multichannel_composite_excitation(
        excitation_protocol.COMMAND_RATE_HZ, channels,
        rng=np.random.default_rng([seed, channel, VALIDATION_SEED_STREAM]),
        excited=[names.COMMAND_CHANNELS[channel]], schedule=schedule)
    times = np.concatenate([[0.0], LEAD_IN + excitation.timepts])
    values = np.vstack([excitation_protocol.NOMINAL_COMMAND, excitation.values])
    times = np.append(times, duration)
    values = np.vstack([values, values[-1]])
    values = np.clip(values, box[:, 0], box[:, 1])
    chirp = dataclasses.replace(schedule.chirp, start_time=schedule.chirp.start_time + LEAD_IN)
    return times, values, chirp


def forbidden_seeds(model_file: Path, actor: str) -> set[int]:
    """Seeds the model's identification records and the policy's training recorded."""
    seeds = set()
    data = json.loads(Path(model_file).read_text())
    for channel in data.get("channels", []):
        seed = (channel.get("provenance") or {}).get("seed")
        if isinstance(seed, int):
            seeds.add(seed)
    config = walkers.parse_walker_spec(actor, check=False)
    if isinstance(config, walkers.PolicyWalkerConfig):
        from drake_cassie.policy.checkpoint import load_policy
        training = load_policy(config.checkpoint).spec.training or {}
        if isinstance(training.get("seed"), int):
            seeds.add(training["seed"])
    return seeds


# ----- runs ---------------------------------------------------------------------

RECORD_VERSION = 2
"""Side-by-side records of an older version are simulated again (2: the surrogate's
outputs include the model's output offsets)."""


@dataclasses.dataclass
class SideBySideRun:
    """One channel's run of the side-by-side diagram, logged every LOG_PERIOD s.

    Arrays: time (N,) s; command (N, 4); closed_loop_outputs,
    surrogate_outputs (N, 4) [vx m/s, vy m/s, z m, yaw_rate rad/s];
    closed_loop_pose_world, surrogate_pose_world (N, 3) [x m, y m, yaw rad].
    """

    actor: str
    model: str
    channel: str
    seed: int
    duration: float
    time: np.ndarray
    command: np.ndarray
    closed_loop_outputs: np.ndarray
    surrogate_outputs: np.ndarray
    closed_loop_pose_world: np.ndarray
    surrogate_pose_world: np.ndarray
    fell_at: float | None
    fall_reason: str | None
    wall_time: float

    ARRAYS = ("time", "command", "closed_loop_outputs", "surrogate_outputs",
              "closed_loop_pose_world", "surrogate_pose_world")
    FIELDS = ("actor", "model", "channel", "seed", "duration", "fell_at", "fall_reason",
              "wall_time")

    def save(self, stem: Path) -> None:
        """The run record ``stem``.npz / ``stem``.json (:func:`drake_cassie.records.write_run`)."""
        sidecar = records.run_sidecar(
            actor=self.actor, actor_sha256=walkers.walker_sha256(self.actor), seed=self.seed,
            config={"experiment": "validation beside the surrogate", "model": self.model,
                    "channel": self.channel, "duration": self.duration,
                    "record_version": RECORD_VERSION},
            wall_time=self.wall_time,
            outcome=("completed" if self.fell_at is None
                     else f"fell at t = {self.fell_at:.2f} s: {self.fall_reason}"),
            **{name: getattr(self, name) for name in self.FIELDS
               if name not in ("actor", "seed", "wall_time")})
        records.write_run(stem, {name: getattr(self, name) for name in self.ARRAYS}, sidecar)

    @classmethod
    def load(cls, stem: Path) -> "SideBySideRun":
        arrays, sidecar = records.read_run(stem)
        return cls(**{name: sidecar[name] for name in cls.FIELDS},
                   **{name: arrays[name] for name in cls.ARRAYS})


def run_side_by_side(actor: str, model_file: str, channel: int, duration: float,
                     seed: int) -> SideBySideRun:
    """Simulate one channel's validation run of Cassie beside its surrogate (stops at a fall)."""
    from pydrake.systems.analysis import Simulator
    from drake_cassie.robot.fall_detection import FallDetected, FallMonitor
    from drake_cassie.sysid.excitation import make_excitation_source
    times, commands, _ = validation_commands(channel, duration, seed,
                                             walkers.walker_command_box(actor))
    source = make_excitation_source(times, commands, interpolation="zero_order_hold")
    diagram = walkers.MakeSideBySideDiagram(actor, f"surrogate:{model_file}",
                                            command_source=source, log_period=LOG_PERIOD)
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    walkers.SetSideBySideInitialConditions(diagram, root, [0.0, 0.0, 0.0], commands[0])
    cassie = diagram.GetSubsystemByName(walkers.CLOSED_LOOP_NAME).cassie
    monitor = FallMonitor(diagram, cassie)
    simulator.set_monitor(monitor)
    simulator.Initialize()
    ports = {name: diagram.GetOutputPort(name) for name in SideBySideRun.ARRAYS[1:]}
    logs = {name: [] for name in SideBySideRun.ARRAYS}
    start = time.perf_counter()
    try:
        for t in np.arange(0.0, duration + 1e-9, LOG_PERIOD):
            monitor.advance(simulator, t)
            logs["time"].append(t)
            for name, port in ports.items():
                logs[name].append(port.Eval(root).copy())
    except FallDetected:
        pass  # keep what was simulated before the fall
    wall = time.perf_counter() - start
    arrays = {name: np.array(values, dtype=float) for name, values in logs.items()}
    for name in SideBySideRun.ARRAYS[1:]:
        arrays[name] = arrays[name].reshape(-1, 3 if name.endswith("pose_world") else 4)
    return SideBySideRun(actor, str(model_file), names.OUTPUT_CHANNELS[channel], seed,
                         duration, **arrays, fell_at=monitor.fall_time,
                         fall_reason=monitor.reason, wall_time=wall)


def _run_channel(job) -> str:
    actor, model_file, channel, duration, seed, stem = job
    stem = Path(stem)
    if not (records.run_finished(stem) and
            records.read_run_sidecar(stem)["config"].get("record_version") == RECORD_VERSION):
        run_side_by_side(actor, model_file, channel, duration, seed).save(stem)
    return str(stem)


# ----- scoring --------------------------------------------------------------------

def scored_mask(timepts, fell_at: float | None, start: float = FIT_START) -> np.ndarray:
    """Samples from ``start`` s up to the fall (or the end)."""
    timepts = np.asarray(timepts, dtype=float)
    end = timepts[-1] if fell_at is None else min(fell_at, timepts[-1])
    return (timepts >= start) & (timepts <= end)


def channel_fits(timepts, measured, predicted, *, chirp: ChirpSpec | None = None) -> dict:
    """Fit % of ``predicted`` against ``measured`` (1-D, uniform ``timepts``, already scored).

    Returns {"fit_percent": free run, "fit_percent_lowpassed": against the
    5 Hz zero-phase low-pass of ``measured``, "fit_percent_chirp": on the
    chirp's samples (None without a chirp or with < 2 s of it)}.
    """
    timepts = np.asarray(timepts, dtype=float)
    measured = np.asarray(measured, dtype=float)
    predicted = np.asarray(predicted, dtype=float)
    rate = 1.0 / float(np.median(np.diff(timepts)))
    filtered = metrics.lowpass(measured, rate, LOWPASS_CUTOFF_HZ)
    result = {"fit_percent": metrics.fit_percent(measured, predicted),
              "fit_percent_lowpassed": metrics.fit_percent(filtered, predicted),
              "fit_percent_chirp": None}
    if chirp is not None:
        in_chirp = (timepts >= chirp.start_time) & (timepts <= chirp.end_time)
        if in_chirp.sum() * (timepts[1] - timepts[0]) >= 2.0:
            result["fit_percent_chirp"] = metrics.fit_percent(measured[in_chirp],
                                                              predicted[in_chirp])
    return result


def kalman_state_estimates(model: IdentifiedMimoModel, dt: float, commands,
                           outputs) -> np.ndarray:
    """(N, n) filtered model states x[k|k] from measured ``outputs`` (N, 4) and ``commands``.

    The navigation planner's steady-state Kalman filter (default
    ``KalmanFilterConfig`` noise levels, period ``dt``) on the model with its
    output offsets removed from the measurements; starts at the steady state
    of ``commands[0]``.
    """
    from drake_cassie.navigation.state_estimator import (KalmanFilterConfig,
                                                         steady_state_kalman_gain,
                                                         steady_state_of)
    Ad, Bd, Cd, M, _ = steady_state_kalman_gain(model, KalmanFilterConfig(period=dt))
    commands = np.asarray(commands, dtype=float)
    measured = np.asarray(outputs, dtype=float) - model.output_offsets
    estimates = np.empty((commands.shape[0], model.num_states))
    x_post = steady_state_of(model, commands[0])
    estimates[0] = x_post
    for k in range(1, commands.shape[0]):
        x_prior = Ad @ x_post + Bd @ commands[k - 1]
        x_post = x_prior + M @ (measured[k] - Cd @ x_prior)
        estimates[k] = x_post
    return estimates


def window_drifts(model: IdentifiedMimoModel, timepts, commands, states, poses_world, *,
                  window: float = DRIFT_WINDOW, stride: float = DRIFT_STRIDE,
                  start: float = FIT_START, end: float | None = None):
    """Drift of the surrogate from Cassie after ``window`` s, windows every ``stride`` s.

    Each window starts at sample k (time >= ``start``, ending by ``end`` s,
    default the record's end) with the surrogate's model state ``states[k]``
    and pose ``poses_world[k]`` [x, y, yaw] (Cassie's), is driven by the
    logged ``commands`` (held over each sample, ZOH), its outputs
    ``C x + output_offset`` integrated into the planar pose (trapezoidal, the
    heading-frame velocity rotated by yaw), and compared with
    ``poses_world`` at the window end.

    Returns:
        (window start times (W,) s, position drift (W,) m, |yaw drift| (W,) rad).
    """
    timepts = np.asarray(timepts, dtype=float)
    commands = np.asarray(commands, dtype=float)
    states = np.asarray(states, dtype=float)
    poses = np.asarray(poses_world, dtype=float)
    dt = float(timepts[1] - timepts[0])
    horizon = int(round(window / dt))
    step = max(1, int(round(stride / dt)))
    end = timepts[-1] if end is None else min(end, timepts[-1])
    last = int(np.searchsorted(timepts, end + 1e-9, side="right")) - 1 - horizon
    first = int(np.searchsorted(timepts, start - 1e-9))
    starts = np.arange(first, last + 1, step)
    if starts.size == 0:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    Ad, Bd, Cd, _ = model.discretize(dt)
    offsets = model.output_offsets
    x = states[starts].copy()
    pose = poses[starts].copy()

    def planar_velocity(outputs, yaw):
        c, s = np.cos(yaw), np.sin(yaw)
        vx, vy = outputs[:, 0], outputs[:, 1]
        return np.column_stack([vx * c - vy * s, vx * s + vy * c])

    outputs = x @ Cd.T + offsets
    for j in range(horizon):
        x = x @ Ad.T + commands[starts + j] @ Bd.T
        next_outputs = x @ Cd.T + offsets
        next_yaw = pose[:, 2] + 0.5 * dt * (outputs[:, 3] + next_outputs[:, 3])
        pose[:, :2] += 0.5 * dt * (planar_velocity(outputs, pose[:, 2]) +
                                   planar_velocity(next_outputs, next_yaw))
        pose[:, 2] = next_yaw
        outputs = next_outputs
    walked = poses[starts + horizon]
    position = np.linalg.norm(pose[:, :2] - walked[:, :2], axis=1)
    yaw = np.abs(np.angle(np.exp(1j * (pose[:, 2] - walked[:, 2]))))
    return timepts[starts], position, yaw


def drift_summary(values) -> dict:
    """Mean, 95th, 99th percentile and max of a drift sample (None for an empty one)."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return {"windows": 0, "mean": None, "p95": None, "p99": None, "max": None}
    p95, p99 = np.percentile(values, DRIFT_PERCENTILES)
    return {"windows": int(values.size), "mean": float(values.mean()), "p95": float(p95),
            "p99": float(p99), "max": float(values.max())}


@dataclasses.dataclass
class ChannelComparison:
    channel: str
    fell_at: float | None
    fall_reason: str | None
    identification_fit_percent: float | None
    fits: dict
    fit_percent_without_offset: float | None
    position_drift: np.ndarray  # m
    yaw_drift: np.ndarray  # rad
    scored_seconds: float

    def to_dict(self) -> dict:
        return {"channel": self.channel, "fell_at": self.fell_at, "fall_reason": self.fall_reason,
                "scored_seconds": round(self.scored_seconds, 3),
                "identification_fit_percent": self.identification_fit_percent, **self.fits,
                "fit_percent_without_offset": self.fit_percent_without_offset,
                "position_drift_m": drift_summary(self.position_drift),
                "yaw_drift_rad": drift_summary(self.yaw_drift)}


def compare_channel(run: SideBySideRun, model: IdentifiedMimoModel, channel: int,
                    chirp: ChirpSpec) -> ChannelComparison:
    """Fit % and 2 s drift of the surrogate on one channel's run (see the module docstring)."""
    mask = scored_mask(run.time, run.fell_at)
    offsets = model.output_offsets
    identification_fit = model.channels[channel].fit_percent
    fits = {"fit_percent": None, "fit_percent_lowpassed": None, "fit_percent_chirp": None}
    without_offset = None
    if mask.sum() * LOG_PERIOD > 2.0:
        measured = run.closed_loop_outputs[mask, channel]
        surrogate = run.surrogate_outputs[mask, channel]
        fits = channel_fits(run.time[mask], measured, surrogate, chirp=chirp)
        without_offset = metrics.fit_percent(measured, surrogate - offsets[channel])
    end = run.time[-1] if run.fell_at is None else min(run.fell_at, run.time[-1])
    position, yaw = np.zeros(0), np.zeros(0)
    if run.time.size > 2:
        states = kalman_state_estimates(model, LOG_PERIOD, run.command, run.closed_loop_outputs)
        _, position, yaw = window_drifts(model, run.time, run.command, states,
                                         run.closed_loop_pose_world, end=end)
    return ChannelComparison(run.channel, run.fell_at, run.fall_reason, identification_fit, fits,
                             without_offset, position, yaw, float(mask.sum() * LOG_PERIOD))


# ----- report -----------------------------------------------------------------------

def _number(value, digits: int = 2, width: int = 7) -> str:
    return f"{'-':>{width}}" if value is None or not np.isfinite(value) else \
        f"{value:{width}.{digits}f}"


def format_table(comparisons: list[ChannelComparison]) -> str:
    lines = [f"{'channel':>9} {'fell at':>8} {'id fit%':>7} {'fit %':>7} {'LP fit%':>7} "
             f"{'chirp%':>7} | {'2 s position drift (m)':^31} | {'2 s yaw drift (rad)':^31}",
             f"{'':>9} {'(s)':>8} {'':>7} {'':>7} {'':>7} {'':>7} | "
             f"{'mean':>7} {'p95':>7} {'p99':>7} {'max':>7} | "
             f"{'mean':>7} {'p95':>7} {'p99':>7} {'max':>7}"]
    for c in comparisons:
        position, yaw = drift_summary(c.position_drift), drift_summary(c.yaw_drift)
        fell = "-" if c.fell_at is None else f"{c.fell_at:.1f}"
        lines.append(
            f"{c.channel:>9} {fell:>8} {_number(c.identification_fit_percent)} "
            f"{_number(c.fits['fit_percent'])} {_number(c.fits['fit_percent_lowpassed'])} "
            f"{_number(c.fits['fit_percent_chirp'])} | "
            + " ".join(_number(position[k], 3) for k in ("mean", "p95", "p99", "max")) + " | "
            + " ".join(_number(yaw[k], 3) for k in ("mean", "p95", "p99", "max")))
    return "\n".join(lines)


def write_plots(runs, comparisons, model: IdentifiedMimoModel, chirps, stem: str,
                directory: Path) -> list[Path]:
    from matplotlib.figure import Figure
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for channel, (run, comparison, chirp) in enumerate(zip(runs, comparisons, chirps)):
        figure = Figure(figsize=(9.0, 3.4))
        axes = figure.add_subplot()
        t = run.time
        measured = run.closed_loop_outputs[:, channel]
        axes.plot(t, run.command[:, channel], color="0.3", lw=0.8, ls="--", label="command")
        axes.plot(t, measured, color="0.6", lw=0.5, label="Cassie")
        if t.size > 30:
            axes.plot(t, metrics.lowpass(measured, 1.0 / LOG_PERIOD, LOWPASS_CUTOFF_HZ),
                      color="k", lw=0.9, label=f"Cassie, {LOWPASS_CUTOFF_HZ:g} Hz low-pass")
        fit = comparison.fits["fit_percent"]
        label = "surrogate" + ("" if fit is None else f" (fit {fit:.1f} %)")
        axes.plot(t, run.surrogate_outputs[:, channel], color="C0", lw=1.0,
                  label=label)
        axes.axvspan(chirp.start_time, chirp.end_time, color="C1", alpha=0.08,
                     label=f"chirp 0-{chirp.end_frequency_hz:g} Hz")
        if run.fell_at is not None:
            axes.axvline(run.fell_at, color="r", lw=1.0, label=f"fall {run.fell_at:.1f} s")
        axes.set(xlabel="time (s)", ylabel=f"{run.channel} ({names.OUTPUT_UNITS[channel]})",
                 title=f"{stem}: {run.channel}, validation seed {run.seed}")
        axes.legend(fontsize=7, loc="upper right")
        axes.grid(alpha=0.3)
        written.append(_save_figure(figure, directory / f"{stem}_{run.channel}.png"))
    figure = Figure(figsize=(10.0, 3.6))
    for index, (attribute, unit) in enumerate((("position_drift", "m"), ("yaw_drift", "rad"))):
        axes = figure.add_subplot(1, 2, index + 1)
        for comparison in comparisons:
            values = getattr(comparison, attribute)
            if values.size:
                axes.hist(values, bins=30, histtype="step", lw=1.2,
                          label=f"{comparison.channel} (p99 {np.percentile(values, 99):.3f})")
        axes.set(xlabel=f"{attribute.replace('_', ' ')} after {DRIFT_WINDOW:g} s ({unit})",
                 ylabel="windows")
        axes.legend(fontsize=7)
        axes.grid(alpha=0.3)
    figure.suptitle(f"{stem}: surrogate drift from Cassie, windows reset from Cassie's state")
    written.append(_save_figure(figure, directory / f"{stem}_drift.png"))
    return written


def _save_figure(figure, path: Path) -> Path:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    FigureCanvasAgg(figure)
    figure.tight_layout()
    save_figure_png(figure, path, dpi=90)
    return path


# ----- command line --------------------------------------------------------------------

def check_arguments(actor: str, model_file: Path | None, seed: int, duration: float):
    """(actor config, model file, model) or CompareError / WalkerSpecError with one line."""
    config = walkers.parse_walker_spec(actor)
    if not walkers.is_cassie_walker(config):
        raise CompareError(f"--actor must be a Cassie walker (expert or policy:<checkpoint>); "
                           f"received '{actor}'")
    model_file = Path(model_file) if model_file is not None else \
        walkers.identified_model_file(config)
    model = walkers.load_walker_model(model_file)
    if not np.isfinite(duration) or duration < LEAD_IN + FIT_START + DRIFT_WINDOW:
        raise CompareError(f"--duration must be at least {LEAD_IN + FIT_START + DRIFT_WINDOW} s "
                           f"(lead-in, settling, one drift window); received {duration}")
    used = forbidden_seeds(model_file, walkers.walker_spec(config))
    if seed in used:
        raise CompareError(f"--seed {seed} was used to identify the model or train the policy "
                           f"(seeds {sorted(used)}); pick another validation seed")
    return config, model_file, model


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="drake-cassie compare", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--actor", default=DEFAULT_ACTOR)
    parser.add_argument("--model", type=Path, default=None,
                        help="identified model (default models/identified/<actor name>.json)")
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED)
    parser.add_argument("--duration", type=float, default=DEFAULT_DURATION,
                        help="simulated seconds per channel run, lead-in included")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--results", type=Path, default=Path("results/compare"))
    parser.add_argument("--output-dir", type=Path, default=paths.DIAGRAMS_DIR / "comparison")
    args = parser.parse_args(argv)
    try:
        config, model_file, model = check_arguments(args.actor, args.model, args.seed,
                                                    args.duration)
    except (CompareError, walkers.WalkerSpecError) as error:
        print(f"drake-cassie compare: error: {error}", file=sys.stderr)
        return 2
    actor = walkers.walker_spec(config)
    stem = walkers.walker_name(config)
    box = walkers.walker_command_box(config)
    run_dir = args.results / f"{stem}_{args.duration:g}s_seed{args.seed}"
    jobs = [(actor, str(model_file), c, args.duration, args.seed,
             str(run_dir / names.OUTPUT_CHANNELS[c])) for c in range(4)]
    start = time.perf_counter()
    runs = [SideBySideRun.load(s) for s in parallel_map(_run_channel, jobs, args.workers)]
    chirps = [validation_commands(c, args.duration, args.seed, box)[2] for c in range(4)]
    comparisons = [compare_channel(run, model, c, chirps[c]) for c, run in enumerate(runs)]
    print(f"{actor} beside {model_file}: validation seed {args.seed}, {args.duration:g} s per "
          f"channel (steps, ramps, 0-{CHIRP_END_FREQUENCY_HZ:g} Hz chirp), scored from "
          f"{FIT_START:g} s; drift after {DRIFT_WINDOW:g} s windows every {DRIFT_STRIDE:g} s")
    print(format_table(comparisons))
    for c in comparisons:
        if c.fell_at is not None:
            print(f"{c.channel}: Cassie fell at {c.fell_at:.2f} s ({c.fall_reason}); "
                  f"scored up to the fall")
    args.output_dir.mkdir(parents=True, exist_ok=True)
    report = {"format": "drake_cassie.surrogate_comparison", "version": 1,
              "actor": actor, "model": str(model_file), "seed": args.seed,
              "seed_sequence": f"default_rng([seed, channel, {VALIDATION_SEED_STREAM}])",
              "duration_s": args.duration, "lead_in_s": LEAD_IN, "fit_start_s": FIT_START,
              "log_period_s": LOG_PERIOD, "lowpass_cutoff_hz": LOWPASS_CUTOFF_HZ,
              "chirp_hz": [0.0, CHIRP_END_FREQUENCY_HZ], "segment_shares": SEGMENT_SHARES,
              "nominal_command": excitation_protocol.NOMINAL_COMMAND.tolist(),
              "amplitude_ranges": [list(r) for r in excitation_protocol.AMPLITUDE_RANGES],
              "command_box": box.tolist(), "drift_window_s": DRIFT_WINDOW,
              "drift_stride_s": DRIFT_STRIDE,
              "drift_reset": "pose from Cassie; model state from the steady-state Kalman filter "
                             "(KalmanFilterConfig defaults) on Cassie's outputs",
              "results": str(run_dir),
              "channels": [c.to_dict() for c in comparisons]}
    report_file = args.output_dir / f"{stem}.json"
    report_file.write_text(json.dumps(report, indent=1) + "\n")
    written = write_plots(runs, comparisons, model, chirps, stem, args.output_dir)
    print(f"wrote {report_file} and {len(written)} PNGs to {args.output_dir} "
          f"({time.perf_counter() - start:.0f} s wall)")
    return 0 if all(c.fell_at is None for c in comparisons) else 1


if __name__ == "__main__":
    sys.exit(main())
