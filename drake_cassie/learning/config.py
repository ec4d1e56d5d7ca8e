"""Training hyper-parameters (kept apart from the robot and policy config).

``TrainingConfig`` is one typed tree; ``config_to_dict`` /
``config_from_dict`` turn it into JSON-ready data and back (the run
directory keeps it as ``config.json`` and a resumed run checks it).
"""



import dataclasses
import types
import typing
from pathlib import Path
from typing import Any

import numpy as np

from drake_cassie import names
from drake_cassie.policy.networks import ARCHITECTURES, NetworkConfig
from drake_cassie.robot.cassie_plant import CassieConfig

EXPERTS = ("standing", "walking")
LEARNING_RATE_SCHEDULES = ("constant", "cosine")
COSINE_FINAL_SHARE = 0.01  # a cosine schedule ends at this share of the initial rate


@dataclasses.dataclass
class CommandBox:
    """Commands are drawn uniformly in [low, high] per channel.

    Attributes:
      low, high: [vx_d (m/s), vy_d (m/s), z_d (m), yaw_rate_d (rad/s)].
      edge_share: probability that a channel's value is instead one of its
        two edges (either with probability 1/2), so more consecutive
        commands are full reversals (hard-case mining); 0 draws exactly as
        a plain uniform box.
    """

    low: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.85, 0.0])
    high: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 1.0, 0.0])
    edge_share: float = 0.0

    def validate(self) -> None:
        for name in ("low", "high"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (len(names.COMMAND_CHANNELS),) or not np.all(np.isfinite(value)):
                raise ValueError(f"CommandBox.{name} needs {len(names.COMMAND_CHANNELS)} finite "
                                 f"values {list(names.COMMAND_CHANNELS)}; "
                                 f"got {getattr(self, name)}")
        if np.any(np.asarray(self.low) > np.asarray(self.high)):
            raise ValueError(f"CommandBox.low must be <= high; got low {self.low}, "
                             f"high {self.high}")
        if not 0.0 <= self.edge_share <= 1.0:
            raise ValueError(f"CommandBox.edge_share must be in [0, 1]; got {self.edge_share}")

    def sample(self, rng: np.random.Generator, count: int = 1) -> np.ndarray:
        """``count`` commands (count, 4)."""
        low, high = np.asarray(self.low, float), np.asarray(self.high, float)
        values = rng.uniform(low, high, size=(count, len(self.low)))
        if self.edge_share > 0.0:
            at_edge = rng.random(values.shape) < self.edge_share
            edges = np.where(rng.random(values.shape) < 0.5, low, high)
            values = np.where(at_edge, edges, values)
        return values


def default_command_box(expert: str) -> CommandBox:
    """The command box of an expert: heights only for standing; the walking prototype's range."""
    if expert == "standing":
        return CommandBox()
    # Speeds the ALIP prototype walked at for 20 s without a fall
    # (../shared/reference/walking_control.md), heights it crouched to.
    return CommandBox(low=[-0.3, -0.2, 0.85, -0.4], high=[1.0, 0.2, 1.0, 0.4])


@dataclasses.dataclass
class TrainingConfig:
    """Behaviour cloning then DAgger.

    Attributes:
      expert: "standing" or "walking".
      seed: seeds every draw (numpy Generators and torch).
      dagger_iterations: DAgger iterations after the behaviour-cloning one
        (iteration 0), so the run has dagger_iterations + 1 iterations.
      expert_rollouts: rollouts of the noisy expert at iteration 0.
      rollouts_per_iteration: rollouts of the network (expert in shadow) per
        DAgger iteration.
      rollout_duration: s of simulated time per rollout (a fall ends it).
      command_hold: s each drawn command is held within a rollout.
      command_box: where commands are drawn.
      excitation_share: probability that a rollout's commands are, instead
        of box draws, a rollout-long window of the identification experiment's
        composite excitation (random steps, ramps and a 0-1 Hz chirp on one
        of excitation_channels about the nominal command; a share
        excitation_chirp_share of the windows inside the chirp), so the
        network also learns the commands it is identified with. 0 draws
        exactly as before.
      excitation_channels: the command channels (names.COMMAND_CHANNELS
        names) a window may excite, drawn uniformly; all four by default.
      excitation_chirp_share: probability a window lies inside the closing
        chirp (else anywhere in the composite); 0.5 by default.
      action_noise_std: rad, Gaussian noise added to the expert's targets
        (fresh every tick) when the expert drives. The standing expert (ankle
        balance only, no stepping) falls within 4 s at 0.01 rad, holds at
        0.006 rad from rest, but falls at 0.005 rad with a 0.01 m/s initial
        velocity (checked on a few seeds), hence 0.003.
      initial_pelvis_velocity_std: m/s, spread of the initial pelvis velocity
        (world x, y, z) about rest (the standing expert falls from 0.05 m/s
        forward, holds 0.02 m/s without action noise).
      expert_share_start, expert_share_iterations: DAgger mixing (Ross et
        al. 2011, beta_i). At DAgger iteration i the plant is driven by
        beta_i * expert + (1 - beta_i) * network targets, with beta_i falling
        linearly from expert_share_start at i = 1 to 0 at
        i = expert_share_iterations + 1 (0 disables mixing). Early networks
        then visit states near the expert's instead of falling in a second.
      gradient_steps: Adam steps per iteration over the aggregated data.
      batch_size: samples per step.
      learning_rate: Adam step size (the initial one under a cosine schedule).
      learning_rate_schedule: "constant", or "cosine": every iteration's
        gradient steps decay the rate from learning_rate to 1 % of it (a warm
        restart per iteration, Adam's moments kept), so each iteration ends
        converged like a refit instead of at a constant rate.
      num_workers: parallel rollout processes ('spawn'); <= 1 runs in-process.
      policy_period: s between policy (and expert) ticks.
      gait_period: s, the gait clock's period.
      network: architecture and sizes.
      cassie: the plant.
      initial_dataset: path of another run's dataset.npz, or None. Its
        rollouts (expert-labelled, whoever drove) join iteration 0's data:
        a new network starts from an earlier run's aggregate.
      initial_policy: checkpoint path, or None. Iteration 0 fine-tunes it
        (its spec and normalisation are kept) instead of a fresh network.
      mirror_images: train on every rollout and its left-right mirror image
        (``drake_cassie.learning.mirror``): twice the states per rollout.
      training_threads: torch intra-op threads of the training steps (the
        rollouts and the steps take turns, so both cores can train).
    """

    expert: str = "standing"
    seed: int = 0
    dagger_iterations: int = 4
    expert_rollouts: int = 8
    rollouts_per_iteration: int = 4
    rollout_duration: float = 4.0
    command_hold: float = 2.0
    command_box: CommandBox = dataclasses.field(default_factory=CommandBox)
    excitation_share: float = 0.0
    excitation_channels: list[str] = dataclasses.field(
        default_factory=lambda: list(names.COMMAND_CHANNELS))
    excitation_chirp_share: float = 0.5
    action_noise_std: float = 0.003
    initial_pelvis_velocity_std: float = 0.005
    expert_share_start: float = 0.0
    expert_share_iterations: int = 0
    gradient_steps: int = 2000
    batch_size: int = 256
    learning_rate: float = 1e-3
    learning_rate_schedule: str = "constant"
    num_workers: int = 2
    policy_period: float = 0.03
    gait_period: float = 0.8
    network: NetworkConfig = dataclasses.field(default_factory=NetworkConfig)
    cassie: CassieConfig = dataclasses.field(default_factory=CassieConfig)
    initial_dataset: typing.Optional[str] = None
    initial_policy: typing.Optional[str] = None
    mirror_images: bool = False
    training_threads: int = 1

    def validate(self) -> None:
        if self.expert not in EXPERTS:
            raise ValueError(f"Unknown expert '{self.expert}'. Valid experts are: {list(EXPERTS)}")
        if self.network.architecture not in ARCHITECTURES:
            raise ValueError(f"Unknown architecture '{self.network.architecture}'. "
                             f"Valid architectures are: {list(ARCHITECTURES)}")
        for name in ("dagger_iterations",):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0; got {getattr(self, name)}")
        for name in ("expert_rollouts", "rollouts_per_iteration", "gradient_steps",
                     "batch_size", "training_threads"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1; got {getattr(self, name)}")
        for name in ("rollout_duration", "command_hold", "learning_rate", "policy_period",
                     "gait_period"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be positive; got {value}")
        for name in ("action_noise_std", "initial_pelvis_velocity_std"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0; got {getattr(self, name)}")
        if self.learning_rate_schedule not in LEARNING_RATE_SCHEDULES:
            raise ValueError(f"Unknown learning_rate_schedule '{self.learning_rate_schedule}'. "
                             f"Valid schedules are: {list(LEARNING_RATE_SCHEDULES)}")
        if not 0.0 <= self.excitation_share <= 1.0:
            raise ValueError(f"excitation_share must be in [0, 1]; got {self.excitation_share}")
        unknown = [c for c in self.excitation_channels if c not in names.COMMAND_CHANNELS]
        if unknown or not self.excitation_channels:
            raise ValueError(f"excitation_channels must be a non-empty subset of "
                             f"{list(names.COMMAND_CHANNELS)}; got {self.excitation_channels}")
        if not 0.0 <= self.excitation_chirp_share <= 1.0:
            raise ValueError(f"excitation_chirp_share must be in [0, 1]; got "
                             f"{self.excitation_chirp_share}")
        if not 0.0 <= self.expert_share_start <= 1.0:
            raise ValueError(f"expert_share_start must be in [0, 1]; got "
                             f"{self.expert_share_start}")
        if self.expert_share_iterations < 0:
            raise ValueError(f"expert_share_iterations must be >= 0; got "
                             f"{self.expert_share_iterations}")
        ratio = self.policy_period / self.cassie.time_step
        if abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise ValueError(f"policy_period {self.policy_period} s must be a whole number of "
                             f"plant time steps ({self.cassie.time_step} s); ratio {ratio}")
        for name in ("initial_dataset", "initial_policy"):
            path = getattr(self, name)
            if path is not None and not Path(path).with_suffix(
                    ".npz" if name == "initial_dataset" else ".json").exists():
                raise ValueError(f"{name} {path} does not exist")
        self.command_box.validate()
        self.cassie.validate()

    def expert_share(self, iteration: int) -> float:
        """beta_i: the expert's share of the applied targets at DAgger ``iteration`` (>= 1)."""
        if self.expert_share_iterations == 0 or iteration < 1:
            return 0.0
        remaining = 1.0 - (iteration - 1) / self.expert_share_iterations
        return float(self.expert_share_start * max(0.0, remaining))

    @property
    def iterations(self) -> int:
        """All iterations: behaviour cloning plus DAgger."""
        return self.dagger_iterations + 1


def config_to_dict(config: Any) -> Any:
    """A dataclass tree as JSON-ready data."""
    return dataclasses.asdict(config)


def config_from_dict(schema: type, data: Any) -> Any:
    """Rebuild a dataclass tree (nested dataclasses, dicts, lists, scalars) from plain data."""
    if dataclasses.is_dataclass(schema):
        if not isinstance(data, dict):
            raise ValueError(f"{schema.__name__}: expected a mapping, received {data!r}")
        hints = typing.get_type_hints(schema)
        known = {f.name for f in dataclasses.fields(schema)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"{schema.__name__}: unknown fields {sorted(unknown)}. "
                             f"Valid fields are: {sorted(known)}")
        return schema(**{k: config_from_dict(hints[k], v) for k, v in data.items()})
    origin = typing.get_origin(schema)
    args = typing.get_args(schema)
    if origin in (typing.Union, types.UnionType):
        if data is None and type(None) in args:
            return None
        return config_from_dict(next(a for a in args if a is not type(None)), data)
    if origin is dict:
        return {k: config_from_dict(args[1], v) for k, v in data.items()}
    if origin in (list, tuple):
        return origin(config_from_dict(args[0], v) for v in data)
    if schema is float:
        return float(data)
    return data
