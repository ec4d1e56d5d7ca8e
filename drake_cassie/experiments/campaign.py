"""The system-identification campaign: identify, validate and stress-test walkers' closed loops.

    drake-cassie campaign --actor <spec> [--actor <spec> ...]
        [--config models/campaigns/paper.yaml] [--engine local|ray] [--address <ray address>]
        [--nominal project|paper ...] [--workers 2] [--results results/campaign]
        [--report diagrams/campaign/report.md]

Actors are Cassie walker specs (:mod:`drake_cassie.walkers`): ``expert``,
``expert:{json overrides}``, ``policy:<checkpoint>``. Several actors (e.g.
checkpoints of one training run) are identified the same way and compared
in the report. Units: vx, vy in m/s, z in m, yaw rate in rad/s, time in s,
frequency in Hz.

For every actor and every nominal command of the config (the project's
``excitation_protocol.NOMINAL_COMMAND`` [0.3 m/s, 0, 0.92 m, 0] and the paper's
[0, 0, 0.98 m, 0] by default) the campaign simulates:

1. **identification**: per channel, the paper's composite (random steps,
   random ramps, a 0 -> 1 Hz chirp; 500 s) on that channel, the others at
   nominal, as ``drake-cassie identify`` does
   (:func:`excitation_protocol.excitation_commands`, :func:`identify.identify_channel`:
   order selection by the paper's rule);
2. **validation**: per channel, fresh random steps and random ramps from
   seeds that neither the identification nor the chirps use (checked);
3. **chirps**: per channel, a chirp alone (others at nominal) for each of
   ``chirps.seeds``; a seed draws a lead-in jitter (the gait phase the sweep
   starts in) and the sweep's sign; and, at the first chirp seed, every pair
   of channels chirped together (the decoupling test).

Commands are clipped to the actor's command box. A walker that falls just
has a shorter record (``fell_at``); every figure it cannot support is
stored as ``{"status": "not computed", "reason": ...}``.

Figures (``<results>/<actor name>/analysis.json``, one block per nominal
and channel; :mod:`.campaign_report` turns them into Markdown):

* identification: the chosen transfer function (poles, zeros in rad/s, DC
  gain, -3 dB bandwidth in Hz, stable, minimum phase, natural frequencies,
  damping) and its fit % on the composite: free run (``raw``), after a 5 Hz
  zero-phase low-pass of the measured output (``lowpassed``, the paper's
  scoring of vy and yaw rate), and ``stride_averaged``: measured and
  predicted outputs averaged over consecutive ``stride_period`` s (one
  sample per stride, a left and a right step), then scored, which takes
  the oscillation at the stepping rate out of the score; the linearity cutoff on the composite's
  chirp.
* validation: the same three fit % of the identified model on each fresh
  record, and the paper's test: fit % of the k-step-ahead prediction
  (:func:`metrics.k_step_ahead_prediction`, k samples at the log rate;
  the paper's k = 5 at 2 kHz is 2.5 ms, here 5 x 5 ms).
* fit versus frequency: fit % (after the 5 Hz low-pass) of the identified
  model on ``window_duration`` windows of each chirp record, and the cutoff
  frequency above which it breaks down
  (:func:`analysis.estimate_cutoff_frequency`), mean and spread over seeds.
* decoupling (the paper's Table I): row = output channel whose model was
  fitted on its chirp alone (the structure identification chose), column =
  an additional chirp on another channel while scoring; diagonal = the fit
  itself; also scored on data before the sweep reaches
  ``decoupling.cutoff_hz``.

Each simulation is a :class:`SimulationTask` whose record (a
:class:`WalkingRun`, ``.npz`` + ``.json``) is written to
``<results>/<actor name>/<task id>`` when it ends; a rerun skips tasks
whose record exists, so an interrupted campaign resumes. The task id ends
with a digest of everything that determines its commands, so a changed
config never reuses a stale record. Engines: ``local`` (``--workers``
spawned processes) or ``ray`` (``ray.init(address=--address)``, one remote
task per simulation; the workers write the records, so ``--results`` must
be on a filesystem they share; ``pip install 'drake_cassie[scale]'``).
"""

import argparse
import dataclasses
import hashlib
import json
import math
import sys
import typing
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from drake_cassie import excitation_protocol, names, paths, walkers
from drake_cassie.experiments import identify
from drake_cassie.experiments.walking_runs import WalkingRun, run_walking
from drake_cassie.parallel import parallel_map
from drake_cassie.records import (complex_list, json_value, load_typed_yaml,
                                  read_run_sidecar, run_finished, write_json_atomic)
from drake_cassie.sysid import analysis, metrics
from drake_cassie.sysid.errors import FitFailedError, SysidDataError
from drake_cassie.sysid.excitation import (ChannelExcitation, ChirpSpec, Excitation,
                                           chirp_experiment, random_ramps, random_steps,
                                           uniform_timepts)
from drake_cassie.sysid.fitting import fit_transfer_function
from drake_cassie.sysid.model import IdentifiedTransferFunction
from drake_cassie.sysid.order_selection import select_order

DEFAULT_CONFIG_FILE = paths.MODELS_DIR / "campaigns" / "paper.yaml"
ANALYSIS_FORMAT = "drake_cassie.campaign_analysis"
ANALYSIS_VERSION = 1
ANALYSIS_FILE_NAME = "analysis.json"
ENGINES = ("local", "ray")
VALIDATION_KINDS = ("steps", "ramps")
# Third entry of the seed sequences, so validation and chirp draws never
# coincide with identification's default_rng([seed, channel]).
VALIDATION_SEED_STREAM = 3101
CHIRP_SEED_STREAM = 3102
LOWPASS_CUTOFF_HZ = metrics.PAPER_LOWPASS_CUTOFF_HZ  # 5 Hz
MIN_SCORED_DURATION = 5.0  # s of walking a record needs (after FIT_START, before a fall)
NOT_COMPUTED = "not computed"

Simulate = Callable[..., WalkingRun]
"""``simulate(actor_spec, times, commands, *, log_period) -> WalkingRun`` (``run_walking``'s)."""


class CampaignError(ValueError):
    """A campaign was requested with a config, actor or engine that cannot be honoured."""


class NotComputed(Exception):
    """A figure the records cannot support (e.g. a fall ended the record first)."""


# ----- configuration (YAML: models/campaigns/*.yaml) ----------------------------------

def _paper_nominals():
    return [NominalCommand("project", [float(v) for v in excitation_protocol.NOMINAL_COMMAND]),
            NominalCommand("paper", [0.0, 0.0, 0.98, 0.0])]


@dataclasses.dataclass
class NominalCommand:
    """A command the campaign is run about.

    Attributes:
      name: file-name-safe label (lower case letters, digits, ``_``).
      command: [vx m/s, vy m/s, z m, yaw rate rad/s] held on the channels not excited.
    """

    name: str = "project"
    command: list[float] = dataclasses.field(
        default_factory=lambda: [float(v) for v in excitation_protocol.NOMINAL_COMMAND])


@dataclasses.dataclass
class IdentificationStudy:
    """The paper's composite per channel (steps 40 %, ramps 40 %, chirp 0 -> 1 Hz 20 %).

    Attributes:
      duration: composite length per channel (s; the paper's 500).
      seed: the fitting seed (``default_rng([seed, channel])``, as identify).
      max_poles: order selection searches 1..max_poles poles.
    """

    duration: float = 500.0
    seed: int = 0
    max_poles: int = 5


@dataclasses.dataclass
class ValidationStudy:
    """Fresh records per channel that no fit uses.

    Attributes:
      kinds: of "steps" (random steps) and "ramps" (random ramps).
      seeds: one record per kind, channel and seed; disjoint from every fitting seed.
      duration: excitation length of a record (s), after the lead-in.
      hold_time_range: [shortest, longest] s per step level / ramp segment.
      prediction_horizon_steps: k of the k-step-ahead prediction (samples at the log period).
    """

    kinds: list[str] = dataclasses.field(default_factory=lambda: list(VALIDATION_KINDS))
    seeds: list[int] = dataclasses.field(default_factory=lambda: [10, 11])
    duration: float = 100.0
    hold_time_range: list[float] = dataclasses.field(default_factory=lambda: [2.0, 6.0])
    prediction_horizon_steps: int = 5


@dataclasses.dataclass
class ChirpStudy:
    """Linear chirps about the nominal: fit versus frequency, cutoff, decoupling.

    Attributes:
      duration: sweep length (s; the paper's 100).
      start_frequency_hz, end_frequency_hz: the sweep (Hz; the paper's 0 -> 1).
      amplitudes: chirp amplitude per channel [m/s, m/s, m, rad/s] about the nominal.
      seeds: at least three; each draws a lead-in jitter and the sweep's sign.
        The first also runs the decoupling pairs and fits the decoupling models.
      lead_in_jitter: the extra lead-in is uniform in [0, lead_in_jitter] s
        (one gait cycle moves the sweep's start through every gait phase).
      window_duration: fit-versus-frequency window (s; 10 s of the paper's sweep = 0.1 Hz).
    """

    duration: float = 100.0
    start_frequency_hz: float = 0.0
    end_frequency_hz: float = 1.0
    amplitudes: list[float] = dataclasses.field(
        default_factory=lambda: [0.5 * (high - low)
                                 for low, high in excitation_protocol.AMPLITUDE_RANGES])
    seeds: list[int] = dataclasses.field(default_factory=lambda: [20, 21, 22])
    lead_in_jitter: float = 0.8
    window_duration: float = 10.0


@dataclasses.dataclass
class DecouplingStudy:
    """The paper's Table I.

    Attributes:
      cutoff_hz: the "before cutoff" entries score data before the sweep
        reaches this frequency (Hz; the paper's f_c = 0.6).
      lowpass: score on measured outputs low-passed at 5 Hz (the paper's
        filter); false scores the raw outputs.
    """

    cutoff_hz: float = analysis.PAPER_CUTOFF_FREQUENCY_HZ
    lowpass: bool = True


@dataclasses.dataclass
class CampaignConfig:
    """The whole campaign (defaults: the paper's protocol; ``models/campaigns/paper.yaml``).

    Attributes:
      nominals: commands the studies are run about.
      amplitude_ranges: [low, high] offsets from the nominal per channel
        (m/s, m/s, m, rad/s) spanned by the composite and the validation records.
      log_period: record sample period (s).
      stride_period: averaging window of the stride-averaged fit (s): one
        stride, a left and a right step (0.8 s, the period of the 1.25 Hz
        stepping sway, which an average over it cancels); a whole number
        of log periods.
      channels: the output channels studied (default all four; the
        decoupling table pairs only these). A cross-policy study may take
        the paper's vy alone.
    """

    nominals: list[NominalCommand] = dataclasses.field(default_factory=_paper_nominals)
    amplitude_ranges: list[list[float]] = dataclasses.field(
        default_factory=lambda: [list(span) for span in excitation_protocol.AMPLITUDE_RANGES])
    log_period: float = identify.LOG_PERIOD
    stride_period: float = 0.8
    identification: IdentificationStudy = dataclasses.field(default_factory=IdentificationStudy)
    validation: ValidationStudy = dataclasses.field(default_factory=ValidationStudy)
    chirps: ChirpStudy = dataclasses.field(default_factory=ChirpStudy)
    decoupling: DecouplingStudy = dataclasses.field(default_factory=DecouplingStudy)
    channels: list[str] = dataclasses.field(default_factory=lambda: list(names.OUTPUT_CHANNELS))

    @property
    def channel_indices(self) -> list[int]:
        """Indices (into names.OUTPUT_CHANNELS) of the studied channels, in that order."""
        return [i for i, name in enumerate(names.OUTPUT_CHANNELS) if name in self.channels]

    @property
    def fitting_seeds(self) -> set[int]:
        """Seeds of the records models are fitted on (identification and chirps)."""
        return {self.identification.seed, *self.chirps.seeds}

    def validate(self) -> None:
        """Raise CampaignError naming the first value that breaks its rule."""
        def require(condition: bool, message: str) -> None:
            if not condition:
                raise CampaignError(message)

        require(bool(self.channels) and len(set(self.channels)) == len(self.channels)
                and set(self.channels) <= set(names.OUTPUT_CHANNELS),
                f"channels must be distinct names of {list(names.OUTPUT_CHANNELS)}; got "
                f"{self.channels}")
        require(len(self.nominals) >= 1, "nominals must list at least one nominal command")
        nominal_names = [n.name for n in self.nominals]
        require(len(set(nominal_names)) == len(nominal_names),
                f"nominal names must be unique; got {nominal_names}")
        for nominal in self.nominals:
            require(bool(nominal.name) and all(ch.islower() or ch.isdigit() or ch == "_"
                                               for ch in nominal.name),
                    f"nominal name {nominal.name!r} must be lower-case letters, digits or '_'")
            require(len(nominal.command) == 4 and all(map(math.isfinite, nominal.command)),
                    f"nominal {nominal.name!r}: command must be 4 finite numbers "
                    f"[vx, vy, z, yaw rate]; got {nominal.command}")
        require(len(self.amplitude_ranges) == 4 and all(
            len(span) == 2 and span[0] <= span[1] for span in self.amplitude_ranges),
            f"amplitude_ranges must be 4 [low, high] pairs with low <= high; "
            f"got {self.amplitude_ranges}")
        require(self.log_period > 0, f"log_period must be > 0 s; got {self.log_period}")
        strides = self.stride_period / self.log_period
        require(self.stride_period > 0 and abs(strides - round(strides)) < 1e-6,
                f"stride_period must be a positive whole number of log periods "
                f"({self.log_period} s); got {self.stride_period}")
        study = self.identification
        require(study.duration > 0, f"identification.duration must be > 0 s; got {study.duration}")
        require(1 <= study.max_poles <= 10,
                f"identification.max_poles must be 1..10; got {study.max_poles}")
        study = self.validation
        require(bool(study.kinds) and set(study.kinds) <= set(VALIDATION_KINDS),
                f"validation.kinds must be some of {list(VALIDATION_KINDS)}; got {study.kinds}")
        require(bool(study.seeds) and len(set(study.seeds)) == len(study.seeds),
                f"validation.seeds must be distinct and at least one; got {study.seeds}")
        require(study.duration > 0, f"validation.duration must be > 0 s; got {study.duration}")
        require(len(study.hold_time_range) == 2 and 0 < study.hold_time_range[0]
                <= study.hold_time_range[1],
                f"validation.hold_time_range must be [shortest, longest] s with 0 < shortest "
                f"<= longest; got {study.hold_time_range}")
        require(study.prediction_horizon_steps >= 1,
                f"validation.prediction_horizon_steps must be >= 1; got "
                f"{study.prediction_horizon_steps}")
        reused = sorted(set(study.seeds) & self.fitting_seeds)
        require(not reused, f"validation.seeds {reused} are also fitting seeds "
                            f"(identification.seed {self.identification.seed}, chirps.seeds "
                            f"{self.chirps.seeds}); validation must use records never fitted")
        study = self.chirps
        require(len(study.seeds) >= 3 and len(set(study.seeds)) == len(study.seeds),
                f"chirps.seeds must be at least three distinct seeds (mean and spread); "
                f"got {study.seeds}")
        require(0 <= study.start_frequency_hz < study.end_frequency_hz,
                f"chirps frequencies must satisfy 0 <= start < end Hz; got "
                f"{study.start_frequency_hz} -> {study.end_frequency_hz}")
        require(study.duration > 0, f"chirps.duration must be > 0 s; got {study.duration}")
        require(0 < study.window_duration <= study.duration / 2,
                f"chirps.window_duration must be in (0, duration / 2] s; got "
                f"{study.window_duration}")
        require(len(study.amplitudes) == 4 and all(a >= 0 for a in study.amplitudes),
                f"chirps.amplitudes must be 4 numbers >= 0; got {study.amplitudes}")
        require(study.lead_in_jitter >= 0,
                f"chirps.lead_in_jitter must be >= 0 s; got {study.lead_in_jitter}")
        require(study.start_frequency_hz < self.decoupling.cutoff_hz <= study.end_frequency_hz,
                f"decoupling.cutoff_hz must lie in the sweep ({study.start_frequency_hz}, "
                f"{study.end_frequency_hz}] Hz; got {self.decoupling.cutoff_hz}")


def load_config(path) -> CampaignConfig:
    """The campaign in a YAML file (unknown keys are errors), validated."""
    return load_typed_yaml(path, CampaignConfig, "campaign config", CampaignError)


# ----- tasks: one simulated run each -------------------------------------------------

@dataclasses.dataclass(frozen=True)
class CompositeExcitation:
    """identify's composite on one channel (``excitation_protocol.excitation_commands``)."""

    duration: float
    amplitude_ranges: tuple[tuple[float, float], ...]
    kind = "identification"


@dataclasses.dataclass(frozen=True)
class ValidationExcitation:
    """Random steps or ramps on one channel from ``default_rng([seed, channel, stream])``."""

    shape: str  # "steps" | "ramps"
    duration: float
    amplitude_ranges: tuple[tuple[float, float], ...]
    hold_time_range: tuple[float, float]

    @property
    def kind(self) -> str:
        return self.shape


@dataclasses.dataclass(frozen=True)
class ChirpExcitation:
    """A linear chirp on one or two channels together (``excitation.chirp_experiment``)."""

    duration: float
    amplitudes: tuple[float, ...]
    start_frequency_hz: float
    end_frequency_hz: float
    lead_in_jitter: float
    kind = "chirp"


@dataclasses.dataclass(frozen=True)
class SimulationTask:
    """One simulated run: the actor, what excites it, about which nominal, from which seed.

    Attributes:
      actor: the walker spec.
      channels: excited channel indices (one, or two for a decoupling pair).
      nominal_name, nominal_command: the nominal [m/s, m/s, m, rad/s].
      seed: the excitation's seed.
      excitation: a Composite-, Validation- or ChirpExcitation.
      command_box: ((low, high),) x 4 the commands are clipped to.
      log_period: record sample period (s).
    """

    actor: str
    channels: tuple[int, ...]
    nominal_name: str
    nominal_command: tuple[float, ...]
    seed: int
    excitation: typing.Union[CompositeExcitation, ValidationExcitation, ChirpExcitation]
    command_box: tuple[tuple[float, float], ...]
    log_period: float

    @property
    def kind(self) -> str:
        """"identification", "steps", "ramps" or "chirp"."""
        return self.excitation.kind

    @property
    def id(self) -> str:
        """Stable, readable and unique: ``<nominal>_<kind>_<channels>_seed<s>_<digest>``."""
        described = json.dumps({"type": type(self.excitation).__name__,
                                **dataclasses.asdict(self)}, sort_keys=True)
        digest = hashlib.sha1(described.encode()).hexdigest()[:8]
        channels = "+".join(names.OUTPUT_CHANNELS[c] for c in self.channels)
        return f"{self.nominal_name}_{self.kind}_{channels}_seed{self.seed}_{digest}"

    def commands(self) -> tuple[np.ndarray, np.ndarray, ChirpSpec | None]:
        """Command times (K,) s, values (K, 4) clipped to the box, and the chirp in run time."""
        nominal = np.asarray(self.nominal_command, dtype=float)
        excitation = self.excitation
        chirp = None
        if isinstance(excitation, CompositeExcitation):
            times, values, chirp = excitation_protocol.excitation_commands(
                self.channels[0], excitation.duration, self.seed, nominal=nominal,
                amplitude_ranges=excitation.amplitude_ranges)
            chirp = dataclasses.replace(
                chirp, start_time=chirp.start_time + excitation_protocol.LEAD_IN)
        elif isinstance(excitation, ValidationExcitation):
            times, values = _validation_commands(self.channels[0], nominal, self.seed, excitation)
        else:
            times, values, chirp = _chirp_commands(self.channels, nominal, self.seed, excitation)
        box = np.asarray(self.command_box, dtype=float)
        return times, np.clip(values, box[:, 0], box[:, 1]), chirp

    @property
    def simulated_duration(self) -> float:
        """Length of the run (s) if the walker does not fall."""
        return float(self.commands()[0][-1])


def _validation_commands(channel: int, nominal: np.ndarray, seed: int,
                         excitation: ValidationExcitation) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng([seed, channel, VALIDATION_SEED_STREAM])
    timepts = uniform_timepts(excitation.duration, excitation_protocol.COMMAND_RATE_HZ)
    values = np.tile(nominal, (timepts.size, 1))
    span = tuple(excitation.amplitude_ranges[channel])
    if excitation.shape == "steps":
        values[:, channel] = random_steps(timepts, amplitude_range=span, rng=rng,
                                          nominal=nominal[channel],
                                          hold_time_range=excitation.hold_time_range)
    else:
        values[:, channel] = random_ramps(timepts, amplitude_range=span, rng=rng,
                                          nominal=nominal[channel],
                                          segment_time_range=excitation.hold_time_range)
    lead_in = excitation_protocol.LEAD_IN
    times = np.concatenate([[0.0], lead_in + timepts, [lead_in + excitation.duration]])
    return times, np.vstack([nominal, values, values[-1]])


def _chirp_commands(channels: Sequence[int], nominal: np.ndarray, seed: int,
                    excitation: ChirpExcitation):
    rng = np.random.default_rng([seed, *channels, CHIRP_SEED_STREAM])
    lead_in = excitation_protocol.LEAD_IN + rng.uniform(0.0, excitation.lead_in_jitter)
    sign = rng.choice([-1.0, 1.0])
    channel_excitations = [ChannelExcitation(name, float(value), (-amplitude, amplitude))
                           for name, value, amplitude in
                           zip(names.COMMAND_CHANNELS, nominal, excitation.amplitudes)]
    experiment = chirp_experiment(
        excitation_protocol.COMMAND_RATE_HZ, channel_excitations,
        [names.COMMAND_CHANNELS[c] for c in channels], duration=excitation.duration,
        start_frequency_hz=excitation.start_frequency_hz,
        end_frequency_hz=excitation.end_frequency_hz, lead_in=lead_in)
    values = experiment.values.copy()
    if sign < 0:  # the sweep mirrored about the nominal
        values = 2.0 * nominal - values
    end = lead_in + excitation.duration
    times = np.append(experiment.timepts, end)
    return times, np.vstack([values, values[-1]]), experiment.chirp


def campaign_tasks(actor: str, config: CampaignConfig, command_box) -> list[SimulationTask]:
    """Every simulation of one actor, longest first: identification, validation, chirps."""
    ranges = tuple(tuple(float(v) for v in span) for span in config.amplitude_ranges)
    box = tuple(tuple(float(v) for v in row) for row in np.asarray(command_box, dtype=float))
    study = config.chirps
    chirp = ChirpExcitation(study.duration, tuple(float(a) for a in study.amplitudes),
                            study.start_frequency_hz, study.end_frequency_hz,
                            study.lead_in_jitter)
    composite = CompositeExcitation(config.identification.duration, ranges)
    tasks = []
    for nominal in config.nominals:
        def task(channels, seed, excitation):
            return SimulationTask(actor, tuple(channels), nominal.name,
                                  tuple(float(v) for v in nominal.command), int(seed), excitation,
                                  box, config.log_period)
        studied = config.channel_indices
        tasks += [task([c], config.identification.seed, composite) for c in studied]
        for shape in config.validation.kinds:
            excitation = ValidationExcitation(shape, config.validation.duration, ranges,
                                              tuple(config.validation.hold_time_range))
            tasks += [task([c], seed, excitation) for c in studied
                      for seed in config.validation.seeds]
        tasks += [task([c], seed, chirp) for c in studied for seed in study.seeds]
        tasks += [task([i, j], study.seeds[0], chirp) for i in studied for j in studied
                  if i < j]
    return tasks


def chirp_task(tasks: Sequence[SimulationTask], nominal: str, channels, seed: int
               ) -> SimulationTask:
    """The chirp task on ``channels`` (in any order) at ``nominal`` and ``seed``."""
    wanted = tuple(sorted(channels))
    for task in tasks:
        if (task.kind == "chirp" and task.nominal_name == nominal and task.channels == wanted
                and task.seed == seed):
            return task
    raise KeyError(f"no chirp task on {wanted} at nominal {nominal!r}, seed {seed}")


# ----- actors -------------------------------------------------------------------------

def actor_name(actor: str) -> str:
    """File-name-safe label: "expert" (+ a digest of its overrides), the checkpoint stem."""
    config = walkers.parse_walker_spec(actor, check=False)
    name = walkers.walker_name(config)
    if isinstance(config, walkers.ExpertWalkerConfig) and config.overrides:
        spec = walkers.walker_spec(config)
        name += "_" + hashlib.sha1(spec.encode()).hexdigest()[:8]
    return name


def check_actors(actors: Sequence[str]) -> dict[str, str]:
    """{actor name: spec} of Cassie walkers with distinct names, or CampaignError (one line)."""
    if not actors:
        raise CampaignError("give at least one --actor (expert, expert:{json}, "
                            "policy:<checkpoint>)")
    checked: dict[str, str] = {}
    for actor in actors:
        try:
            config = walkers.parse_walker_spec(actor)
        except walkers.WalkerSpecError as error:
            raise CampaignError(f"--actor {actor!r}: {error}") from None
        if not walkers.is_cassie_walker(config):
            raise CampaignError(f"--actor {actor!r} is not a Cassie walker; the campaign "
                                f"simulates Cassie (expert, expert:{{json}}, policy:<checkpoint>)")
        name = actor_name(actor)
        if name in checked:
            raise CampaignError(f"--actor {actor!r} and {checked[name]!r} share the results "
                                f"name {name!r}; give checkpoints distinct file names")
        checked[name] = actor
    return checked


# ----- engines ------------------------------------------------------------------------

@dataclasses.dataclass
class SimulationSummary:
    """What one pass of simulations did: task ids run, skipped (record existed), failed."""

    ran: list[str] = dataclasses.field(default_factory=list)
    skipped: list[str] = dataclasses.field(default_factory=list)
    failed: dict[str, str] = dataclasses.field(default_factory=dict)


def record_stem(results: Path, task: SimulationTask) -> Path:
    """``<results>/<actor name>/<task id>`` (the WalkingRun's .npz and .json)."""
    return Path(results) / actor_name(task.actor) / task.id


def record_exists(results: Path, task: SimulationTask) -> bool:
    """True once the task's record is complete (its .json is written last)."""
    return run_finished(record_stem(results, task))


def simulate_and_save(job) -> tuple[str, str | None]:
    """Run one task and save its record; (task id, None) or (task id, the error)."""
    task, stem, simulate = job
    try:
        times, commands, _ = task.commands()
        simulate(task.actor, times, commands, log_period=task.log_period).save(
            stem, seed=task.seed, config=dataclasses.asdict(task))
    except Exception as error:  # noqa: BLE001 -- one failed run must not cost the others
        return task.id, f"{type(error).__name__}: {error}".splitlines()[0]
    return task.id, None


def check_engine(engine: str) -> None:
    if engine not in ENGINES:
        raise CampaignError(f"Unknown engine {engine!r}. Valid engines are: {list(ENGINES)}")


def run_tasks(tasks: Sequence[SimulationTask], results: Path, *, engine: str = "local",
              workers: int = 2, address: str | None = None,
              simulate: Simulate = run_walking) -> SimulationSummary:
    """Simulate the tasks whose record is missing; each record is written as its task ends."""
    check_engine(engine)
    if workers < 1:
        raise CampaignError(f"--workers must be >= 1; got {workers}")
    summary = SimulationSummary()
    pending = []
    for task in tasks:
        if record_exists(results, task):
            summary.skipped.append(task.id)
        else:
            pending.append(task)
    jobs = [(task, str(record_stem(results, task)), simulate) for task in pending]
    if not jobs:
        return summary
    if engine == "local":
        outcomes = parallel_map(simulate_and_save, jobs, min(workers, len(jobs)))
    else:
        outcomes = _run_on_ray(jobs, address, workers)
    for task_id, error in outcomes:
        if error is None:
            summary.ran.append(task_id)
        else:
            summary.failed[task_id] = error
    return summary


def _run_on_ray(jobs, address: str | None, workers: int) -> list:
    try:
        import ray
    except ImportError:
        raise CampaignError("--engine ray needs ray: pip install 'drake_cassie[scale]' "
                            "(ray==2.60.0)") from None
    started_here = not ray.is_initialized()
    if started_here:
        ray.init(address=address, num_cpus=workers if address is None else None,
                 log_to_driver=False)
    try:
        remote = ray.remote(num_cpus=1)(simulate_and_save)
        return ray.get([remote.remote(job) for job in jobs])
    finally:
        if started_here:
            ray.shutdown()


# ----- analysis ----------------------------------------------------------------------

def stride_averages(timepts, values, stride_period: float) -> np.ndarray:
    """Means of ``values`` over consecutive whole strides of ``stride_period`` s from
    ``timepts[0]`` (one sample per stride; a trailing partial stride is dropped)."""
    timepts, dt = _uniform(timepts)
    samples = int(round(stride_period / dt))
    if samples < 1:
        raise SysidDataError(f"stride_period {stride_period} s is shorter than the sample "
                             f"period {dt} s")
    values = np.asarray(values, dtype=float)
    strides = values.size // samples
    return values[: strides * samples].reshape(strides, samples).mean(axis=1)


def stride_averaged_fit(timepts, measured, predicted, stride_period: float) -> float:
    """fit % of the stride averages of ``predicted`` against those of ``measured``."""
    return metrics.fit_percent(stride_averages(timepts, measured, stride_period),
                               stride_averages(timepts, predicted, stride_period))


def _uniform(timepts) -> tuple[np.ndarray, float]:
    timepts = np.asarray(timepts, dtype=float)
    if timepts.size < 2:
        raise SysidDataError(f"need at least 2 samples; received {timepts.size}")
    return timepts, float((timepts[-1] - timepts[0]) / (timepts.size - 1))


def not_computed(reason: str) -> dict:
    return {"status": NOT_COMPUTED, "reason": reason}


def _figures(compute: Callable[[], dict]) -> dict:
    """``compute()`` with status "ok", or the reason it could not be computed."""
    try:
        return {"status": "ok", **compute()}
    except NotComputed as reason:
        return not_computed(str(reason))
    except (SysidDataError, FitFailedError, np.linalg.LinAlgError, RuntimeError) as error:
        return not_computed(f"{type(error).__name__}: {error}".splitlines()[0])


def _load_run(results: Path, task: SimulationTask) -> WalkingRun:
    if not record_exists(results, task):
        raise NotComputed(f"no record {task.id} (simulation failed or not run)")
    return WalkingRun.load(record_stem(results, task))


def _walking_end(run: WalkingRun) -> float:
    """Last time (s) of the record that is walking (FALL_MARGIN s before a fall)."""
    end = float(run.time[-1]) if len(run.time) else 0.0
    return min(end, run.fell_at - identify.FALL_MARGIN) if run.fell_at is not None else end


def _scored_segment(run: WalkingRun, channel: int, *, until: float | None = None):
    """(t, command channel, measured channel, command (N, 4)) from FIT_START to the walking end."""
    end = _walking_end(run) if until is None else min(until, _walking_end(run))
    if end - identify.FIT_START < MIN_SCORED_DURATION:
        fell = f"fell at {run.fell_at:.2f} s" if run.fell_at is not None else \
            f"ends at {run.time[-1] if len(run.time) else 0.0:.2f} s"
        raise NotComputed(f"the record {fell}: less than {MIN_SCORED_DURATION:g} s of walking "
                          f"after {identify.FIT_START:g} s")
    mask = (run.time >= identify.FIT_START) & (run.time <= end + 1e-9)
    return (run.time[mask], run.command[mask, channel], run.measured_outputs[mask, channel],
            run.command[mask])


def _require_chirp_covered(run: WalkingRun, chirp: ChirpSpec, until: float, what: str) -> None:
    end = _walking_end(run)
    if end < until - 1.0:
        fell = f" (fell at {run.fell_at:.2f} s)" if run.fell_at is not None else ""
        raise NotComputed(f"the record ends at {end:.2f} s{fell}, before {what} "
                          f"at {until:.2f} s")


def _output_offset(model: IdentifiedTransferFunction) -> float:
    return float(model.provenance.get("output_offset", 0.0))


def _fit_figures(t, u, y, model: IdentifiedTransferFunction, stride_period: float) -> dict:
    """Free-run fit % raw, after the 5 Hz low-pass, and stride-averaged."""
    offset = _output_offset(model)
    predicted = metrics.simulate(model, t, u, output_offset=offset)
    _, dt = _uniform(t)
    return {"raw": metrics.fit_percent(y, predicted),
            "lowpassed": metrics.fit_percent(metrics.lowpass(y, 1.0 / dt, LOWPASS_CUTOFF_HZ),
                                             predicted),
            "stride_averaged": stride_averaged_fit(t, y, predicted, stride_period)}


def structure_figures(model: IdentifiedTransferFunction) -> dict:
    """Poles, zeros (rad/s), natural frequencies (rad/s), damping, DC gain, bandwidth (Hz)..."""
    summary = analysis.summarize_model(model)
    return {"transfer_function": str(model).split(": ", 1)[-1],
            "num_poles": model.num_poles, "num_zeros": model.num_zeros,
            "poles": complex_list(summary.poles), "zeros": complex_list(summary.zeros),
            "natural_frequencies_rad_s": summary.natural_frequencies_rad_s,
            "damping_ratios": summary.damping_ratios,
            "dc_gain": summary.dc_gain, "bandwidth_hz": summary.bandwidth_hz,
            "is_stable": summary.is_stable, "is_minimum_phase": summary.is_minimum_phase}


def _identification(run: WalkingRun, task: SimulationTask, config: CampaignConfig):
    """(figures, model): identify's order selection on the composite, plus the stride fit."""
    channel = task.channels[0]
    _scored_segment(run, channel)  # enough walking to fit at all?
    identified = identify.identify_channel(
        run, channel, config.identification.duration, task.seed,
        max_poles=config.identification.max_poles, nominal=task.nominal_command,
        amplitude_ranges=task.excitation.amplitude_ranges, log_period=task.log_period)
    t, u, y, offset, chirp = identified.record
    model = identified.model
    predicted = metrics.simulate(model, t, u, output_offset=offset)
    covered = t[-1] > chirp.end_time - 1.0
    cutoff_note = ("no cutoff within the sweep" if covered and not np.isfinite(identified.cutoff_hz)
                   else None if covered else
                   "the record ended (a fall) before the composite's chirp did")
    figures = {"fell_at": run.fell_at, "model": model.to_dict(),
               "selection_table": identified.selection_table,
               "structure": structure_figures(model),
               "fit_percent": {"raw": identified.fit_percent,
                               "lowpassed": identified.fit_percent_lowpassed,
                               "stride_averaged": stride_averaged_fit(t, y, predicted,
                                                                      config.stride_period)},
               "composite_chirp_cutoff_hz": identified.cutoff_hz if covered else None,
               "composite_chirp_cutoff_note": cutoff_note}
    return figures, model


def _validation_record(run: WalkingRun, task: SimulationTask, model: IdentifiedTransferFunction,
                       config: CampaignConfig) -> dict:
    fitted_seed = model.provenance.get("seed")
    if task.seed in config.fitting_seeds or task.seed == fitted_seed:
        raise CampaignError(f"validation record {task.id} has a fitting seed {task.seed}")
    t, u, y, _ = _scored_segment(run, task.channels[0])
    horizon = config.validation.prediction_horizon_steps
    k_step_fit, _ = metrics.compare(model, t, u, y, horizon_steps=horizon,
                                    output_offset=_output_offset(model))
    return {"fell_at": run.fell_at, "fit_percent": _fit_figures(t, u, y, model,
                                                                config.stride_period),
            "k_step_fit_percent": k_step_fit}


def _mean_of(records: list[dict], *keys) -> float | None:
    values = []
    for record in records:
        if record["status"] != "ok":
            continue
        value = record
        for key in keys:
            value = value[key]
        if value is not None and np.isfinite(value):
            values.append(value)
    return float(np.mean(values)) if values else None


def _chirp_curve(run: WalkingRun, task: SimulationTask, model: IdentifiedTransferFunction,
                 config: CampaignConfig) -> dict:
    _, _, chirp = task.commands()
    _require_chirp_covered(run, chirp, chirp.end_time, "the sweep ends")
    t, u, y, _ = _scored_segment(run, task.channels[0])
    curve = analysis.fit_versus_frequency(model, t, u, y, chirp,
                                          window_duration=config.chirps.window_duration,
                                          output_offset=_output_offset(model),
                                          lowpass_cutoff_hz=LOWPASS_CUTOFF_HZ)
    return {"fell_at": run.fell_at, "chirp_start_s": chirp.start_time,
            "frequency_hz": curve.frequency_hz, "fit_percent": curve.fit_percent,
            "cutoff_hz": analysis.estimate_cutoff_frequency(curve)}


def _chirp_summary(per_seed: list[dict]) -> dict:
    """Mean and spread over seeds of the window fits and of the cutoff."""
    curves = [c for c in per_seed if c["status"] == "ok"]
    if not curves:
        return not_computed("no chirp record could be scored: " + "; ".join(
            c["reason"] for c in per_seed))
    fits = np.array([c["fit_percent"] for c in curves], dtype=float)
    cutoffs = np.array([c["cutoff_hz"] for c in curves], dtype=float)
    found = cutoffs[np.isfinite(cutoffs)]
    with np.errstate(invalid="ignore"):
        return {"status": "ok", "seeds_scored": len(curves),
                "frequency_hz": curves[0]["frequency_hz"],
                "fit_percent_mean": np.nanmean(fits, axis=0),
                "fit_percent_std": np.nanstd(fits, axis=0),
                "cutoff_hz_mean": float(found.mean()) if found.size else None,
                "cutoff_hz_std": float(found.std()) if found.size else None,
                "cutoff_hz_min": float(found.min()) if found.size else None,
                "cutoff_hz_max": float(found.max()) if found.size else None,
                "seeds_without_cutoff": int(cutoffs.size - found.size)}


def _decoupling(results: Path, tasks: Sequence[SimulationTask], nominal: str,
                models: list, config: CampaignConfig) -> dict:
    """The paper's Table I from the first chirp seed's single and paired chirps."""
    seed = config.chirps.seeds[0]
    cutoff = config.decoupling.cutoff_hz
    size = len(names.OUTPUT_CHANNELS)
    table = np.full((size, size), np.nan)
    before = np.full((size, size), np.nan)
    reasons: dict[str, str] = {}
    chirp_models: list = [None] * size

    def chirp_record(i: int, j: int):
        try:
            task = chirp_task(tasks, nominal, {i, j}, seed)
        except KeyError:
            raise NotComputed(f"{names.OUTPUT_CHANNELS[j]} is not among this campaign's "
                              "channels") from None
        run = _load_run(results, task)
        _, _, chirp = task.commands()
        _require_chirp_covered(run, chirp, chirp.time_at_frequency(cutoff),
                               f"the sweep reaches {cutoff:g} Hz")
        t, u, y, command = _scored_segment(run, i, until=chirp.end_time)
        if config.decoupling.lowpass:
            y = metrics.lowpass(y, 1.0 / _uniform(t)[1], LOWPASS_CUTOFF_HZ)
        whole = _walking_end(run) >= chirp.end_time - 1.0
        excitation = Excitation(timepts=t, values=command,
                                names=list(names.COMMAND_CHANNELS), chirp=chirp,
                                chirped_channels=tuple(names.COMMAND_CHANNELS[c]
                                                       for c in task.channels))
        return t, u, y, analysis.ChirpRecord(excitation, y[:, None]), whole

    for i in range(size):
        if models[i] is None:
            for j in range(size):
                reasons[f"{i},{j}"] = f"no identified {names.OUTPUT_CHANNELS[i]} model"
            continue
        try:
            t, u, y, _, _ = chirp_record(i, i)
            model, _ = fit_transfer_function(
                t, u, y, models[i].num_poles, models[i].num_zeros,
                input_name=names.COMMAND_CHANNELS[i], output_name=names.OUTPUT_CHANNELS[i],
                provenance={"experiment": f"chirp on {names.COMMAND_CHANNELS[i]} only",
                            "seed": seed, "nominal": nominal,
                            "lowpassed_hz": LOWPASS_CUTOFF_HZ if config.decoupling.lowpass
                            else None})
            if not model.is_stable:
                # The composite's structure can be unstable on the chirp alone;
                # choose the chirp's own structure by the same rule.
                model = select_order(
                    t, u, y, max_poles=config.identification.max_poles,
                    input_name=names.COMMAND_CHANNELS[i], output_name=names.OUTPUT_CHANNELS[i],
                    provenance={"experiment": f"chirp on {names.COMMAND_CHANNELS[i]} only",
                                "seed": seed, "nominal": nominal,
                                "structure": "selected on the chirp (the composite's is "
                                             "unstable on it)",
                                "lowpassed_hz": LOWPASS_CUTOFF_HZ if config.decoupling.lowpass
                                else None}
                ).chosen.model
            if not model.is_stable:
                raise NotComputed(f"every fit on the {names.OUTPUT_CHANNELS[i]} chirp is "
                                  f"unstable")
        except (NotComputed, SysidDataError, FitFailedError, np.linalg.LinAlgError) as error:
            for j in range(size):
                reasons[f"{i},{j}"] = f"no chirp model: {error}".splitlines()[0]
            continue
        chirp_models[i] = model.to_dict()
        for j in range(size):
            try:
                *_, record, whole = chirp_record(i, j)
                # The library's scoring, one entry at a time (a fall may leave others out).
                entry = analysis.decoupling_table([model], {(model.input_name,
                                                             model.input_name): record},
                                                  cutoff_hz=cutoff)
            except (NotComputed, SysidDataError) as error:
                reasons[f"{i},{j}"] = str(error).splitlines()[0]
                continue
            before[i, j] = entry.fit_percent_before_cutoff[0, 0]
            if whole:
                table[i, j] = entry.fit_percent[0, 0]
            else:
                reasons[f"{i},{j}"] = "whole sweep not scored: the record ends (a fall) early"
    decoupling = analysis.DecouplingTable(list(names.OUTPUT_CHANNELS), table, before, cutoff)
    return {"status": "ok", **decoupling.to_dict(), "seed": seed,
            "lowpassed": config.decoupling.lowpass, "not_computed": reasons,
            "chirp_models": chirp_models}


def analyze_nominal(results: Path, nominal: NominalCommand, tasks: Sequence[SimulationTask],
                    config: CampaignConfig) -> dict:
    """All figures of one actor about one nominal command (see the module docstring)."""
    tasks = [t for t in tasks if t.nominal_name == nominal.name]
    channels, models = [], []
    for c, (channel_name, units) in enumerate(zip(names.OUTPUT_CHANNELS, names.OUTPUT_UNITS)):
        identification_task = next((t for t in tasks if t.kind == "identification"
                                    and t.channels == (c,)), None)
        studied = identification_task is not None
        holder: dict = {}

        def identification():
            if not studied:
                raise NotComputed(f"{channel_name} is not among this campaign's channels")
            figures, holder["model"] = _identification(
                _load_run(results, identification_task), identification_task, config)
            return figures
        entry = {"channel": channel_name, "units": units,
                 "identification": _figures(identification)}
        model = holder.get("model")
        models.append(model)
        validation = {}
        for kind in config.validation.kinds:
            records = []
            for task in (t for t in tasks if t.kind == kind and t.channels == (c,)):
                def score(task=task):
                    if model is None:
                        raise NotComputed(f"no identified {channel_name} model")
                    return _validation_record(_load_run(results, task), task, model, config)
                records.append({"seed": task.seed, **_figures(score)})
            validation[kind] = {"records": records,
                                "mean": {"raw": _mean_of(records, "fit_percent", "raw"),
                                         "lowpassed": _mean_of(records, "fit_percent",
                                                               "lowpassed"),
                                         "stride_averaged": _mean_of(records, "fit_percent",
                                                                     "stride_averaged"),
                                         "k_step": _mean_of(records, "k_step_fit_percent")}}
        entry["validation"] = validation
        per_seed = []
        for seed in config.chirps.seeds if studied else []:
            task = chirp_task(tasks, nominal.name, [c], seed)

            def curve(task=task):
                if model is None:
                    raise NotComputed(f"no identified {channel_name} model")
                return _chirp_curve(_load_run(results, task), task, model, config)
            per_seed.append({"seed": seed, **_figures(curve)})
        entry["chirps"] = {"per_seed": per_seed, "summary": _chirp_summary(per_seed) if studied
                           else not_computed(f"{channel_name} is not among this campaign's "
                                             "channels")}
        channels.append(entry)
    return {"name": nominal.name, "command": list(nominal.command), "channels": channels,
            "decoupling": _decoupling(results, tasks, nominal.name, models, config)}


def actor_training(actor: str) -> dict | None:
    """What a policy actor was trained on (its checkpoint sidecar): samples, iteration, refit,
    command distribution; None for the expert and for surrogates."""
    config = walkers.parse_walker_spec(actor, check=False)
    if not isinstance(config, walkers.PolicyWalkerConfig):
        return None
    from drake_cassie.policy.checkpoint import read_spec
    training = read_spec(config.checkpoint).training or {}
    distribution = training.get("command_distribution") or {}
    return {"samples": training.get("samples"), "iteration": training.get("iteration"),
            "refit": training.get("refit") is not None,
            "algorithm": training.get("algorithm", "dagger"),
            "excitation_share": distribution.get("excitation_share")}


CAMPAIGN_PARTS = ("identification", "validation", "chirps", "chirp pairs")


def campaign_part(task: SimulationTask) -> str:
    """Which part of the campaign a simulation serves (:data:`CAMPAIGN_PARTS`)."""
    if task.kind == "identification":
        return "identification"
    if task.kind in VALIDATION_KINDS:
        return "validation"
    return "chirps" if len(task.channels) == 1 else "chirp pairs"


def simulation_cost(results: Path, tasks: Sequence[SimulationTask]) -> dict:
    """Per part: records found, simulated s and wall s (summed over the workers that ran
    them), read from the records' sidecars."""
    parts = {part: {"runs": 0, "simulated_s": 0.0, "wall_s": 0.0} for part in CAMPAIGN_PARTS}
    for task in tasks:
        if not record_exists(results, task):
            continue
        sidecar = read_run_sidecar(record_stem(results, task))
        part = parts[campaign_part(task)]
        part["runs"] += 1
        part["simulated_s"] += float(sidecar.get("duration") or 0.0)
        part["wall_s"] += float(sidecar.get("wall_time") or 0.0)
    return parts


def analyze_actor(results: Path, actor: str, config: CampaignConfig,
                  tasks: Sequence[SimulationTask]) -> dict:
    """The analysis record of one actor from its records (missing ones: not computed)."""
    directory = Path(results) / actor_name(actor)
    records = {t.id: record_exists(results, t) for t in tasks}
    return json_value({
        "format": ANALYSIS_FORMAT, "version": ANALYSIS_VERSION,
        "actor": actor, "actor_name": actor_name(actor), "records": str(directory),
        "training": actor_training(actor),
        "units": dict(zip(names.OUTPUT_CHANNELS, names.OUTPUT_UNITS)),
        "definitions": {
            "fit_percent": "(1 - ||y - y_hat|| / ||y - mean(y)||) x 100, free-run prediction",
            "lowpassed": f"measured output low-passed at {LOWPASS_CUTOFF_HZ:g} Hz (zero phase)",
            "stride_averaged": f"measured and predicted averaged over {config.stride_period:g} s "
                               "strides, one sample each",
            "k_step": f"{config.validation.prediction_horizon_steps}-step-ahead prediction at "
                      f"the {config.log_period:g} s log period",
            "cutoff_hz": "frequency above which the window fit stays more than "
                         f"{analysis.DEFAULT_FIT_DROP_PERCENT:g} points below its "
                         "low-frequency level"},
        "config": dataclasses.asdict(config),
        "simulations": {"tasks": len(records), "missing": sorted(k for k, v in records.items()
                                                                 if not v),
                        "parts": simulation_cost(results, tasks)},
        "nominals": [analyze_nominal(results, nominal, tasks, config)
                     for nominal in config.nominals]})


# ----- the campaign --------------------------------------------------------------------

@dataclasses.dataclass
class CampaignOutcome:
    """Analysis files written and the simulations that failed (task id -> error)."""

    analysis_files: list[Path]
    failed: dict[str, str]
    report: Path | None = None


def run_campaign(actors: Sequence[str], config: CampaignConfig, *, results: Path,
                 engine: str = "local", workers: int = 2, address: str | None = None,
                 simulate: Simulate = run_walking, report: Path | None = None,
                 log: Callable[[str], None] = print) -> CampaignOutcome:
    """Simulate what is missing, analyse every actor, write the report.

    Everything is checked (engine, config, actors) before anything runs;
    records and each ``analysis.json`` are written as they are finished.
    """
    check_engine(engine)
    config.validate()
    checked = check_actors(actors)
    results = Path(results)
    failed: dict[str, str] = {}
    files = []
    for name, actor in checked.items():
        tasks = campaign_tasks(actor, config, walkers.walker_command_box(actor))
        log(f"{name}: {len(tasks)} simulations ({sum(t.simulated_duration for t in tasks):.0f} "
            f"simulated s if none falls), engine {engine}")
        summary = run_tasks(tasks, results, engine=engine, workers=workers, address=address,
                            simulate=simulate)
        log(f"{name}: ran {len(summary.ran)}, reused {len(summary.skipped)}, "
            f"failed {len(summary.failed)}")
        for task_id, error in summary.failed.items():
            log(f"  {task_id} failed: {error}")
        failed.update(summary.failed)
        path = Path(results) / name / ANALYSIS_FILE_NAME
        write_json_atomic(path, analyze_actor(results, actor, config, tasks))
        log(f"wrote {path}")
        files.append(path)
    written = None
    if report is not None:
        from drake_cassie.experiments import campaign_report
        written = campaign_report.write_report(files, report)
        log(f"wrote {written}")
    return CampaignOutcome(files, failed, written)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="drake-cassie campaign", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--actor", action="append", default=[],
                        help="a Cassie walker spec; repeat for several actors")
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG_FILE)
    parser.add_argument("--engine", default="local", help=f"one of {list(ENGINES)}")
    parser.add_argument("--address", default=None,
                        help="Ray cluster address (--engine ray; default: a local Ray)")
    parser.add_argument("--workers", type=int, default=2,
                        help="processes (local) or CPUs of a local Ray")
    parser.add_argument("--nominal", action="append", default=[],
                        help="run only this nominal of the config (by name); repeatable")
    parser.add_argument("--results", type=Path, default=Path("results/campaign"))
    parser.add_argument("--report", type=Path,
                        default=paths.DIAGRAMS_DIR / "campaign" / "report.md")
    args = parser.parse_args(argv)
    try:
        check_engine(args.engine)
        if args.workers < 1:
            raise CampaignError(f"--workers must be >= 1; got {args.workers}")
        config = load_config(args.config)
        if args.nominal:
            known = [n.name for n in config.nominals]
            unknown = sorted(set(args.nominal) - set(known))
            if unknown:
                raise CampaignError(f"--nominal {unknown[0]!r} is not in {args.config}; "
                                    f"its nominals are {known}")
            config.nominals = [n for n in config.nominals if n.name in args.nominal]
        outcome = run_campaign(args.actor, config, results=args.results, engine=args.engine,
                               workers=args.workers, address=args.address, report=args.report)
    except CampaignError as error:
        print(f"drake-cassie campaign: error: {error}", file=sys.stderr)
        return 2
    return 1 if outcome.failed else 0


if __name__ == "__main__":
    sys.exit(main())
