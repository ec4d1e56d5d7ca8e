"""A gymnasium environment on the Drake Cassie: the walking policy's observation and action.

One environment step is one policy tick (``policy_period``, 0.03 s)::

    command (held command_hold s, drawn from the walking box)
        |
        v
    WalkingPolicy's observation  --normalised-->  agent  --normalised action a-->
    targets = action_mean + action_std * a (10 motor positions, rad) --> joint PD --> Cassie

The observation, its history and the command shaping are those of the
policy checkpoint the environment is made from (``WalkingEnvConfig.policy``):
the environment runs that checkpoint's :class:`WalkingPolicy` in the
diagram with an ``action_source`` that applies the agent's action, so an
agent whose action is the network's output walks exactly as the shipped
policy does. The episode's simulation runs on its own thread, and the
action source hands each tick's observation to ``step``'s caller and waits
for the action (the tick's update reads the plant state after the plant's
own step at that time, so the observation exists only inside the update). Observations and actions are the network's normalised ones
(its frozen input and output statistics), so the checkpoint's MLP is the
agent's actor as it stands.

Reward (per step, each term an exponential kernel in [0, 1] times its
weight; the weights sum to 1): tracking of vx, vy, pelvis height z and yaw
rate against the shaped command the policy observes, and regularisers on
motor torque, motor velocity, foot slip (sole speed of a foot on the
ground), pelvis tilt and action rate. Nothing rewards imitation of the
expert or linearity. An episode ends at a fall (``FallMonitor``; the lost
future reward is the fall's cost) or is truncated at ``episode_duration``.

Pydrake is imported before torch (Drake issue 12073).
"""

import dataclasses
import math
import queue
import threading

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

import gymnasium

from drake_cassie import names
from drake_cassie.diagrams import AddMotorTargetsToCassie
from drake_cassie.learning.config import CommandBox
from drake_cassie.policy.checkpoint import load_policy
from drake_cassie.policy.observation import layout_description
from drake_cassie.policy.walking_policy import PolicyTick, WalkingPolicy
from drake_cassie.robot.cassie_plant import AddCassie, CassieConfig, JointPdGains
from drake_cassie.robot.fall_detection import FallDetected, FallMonitor, pelvis_tilt

TRACKING_TERMS = ("vx", "vy", "z", "yaw_rate")
REGULARISER_TERMS = ("torque", "motor_velocity", "foot_slip", "orientation", "action_rate")
REWARD_TERMS = TRACKING_TERMS + REGULARISER_TERMS


@dataclasses.dataclass
class RewardTerm:
    """``weight * exp(-(error / scale)^2)``; the error's units are the term's (see RewardConfig)."""

    weight: float
    scale: float


@dataclasses.dataclass
class RewardConfig:
    """Reward terms. Errors: vx, vy (m/s), z (m), yaw_rate (rad/s) against the observed
    command; torque = RMS motor torque (N m); motor_velocity = RMS motor velocity (rad/s);
    foot_slip = summed horizontal speed (m/s) of the feet whose sole is on the ground;
    orientation = pelvis tilt (rad); action_rate = RMS target change per tick (rad)."""

    vx: RewardTerm = dataclasses.field(default_factory=lambda: RewardTerm(0.2, 0.25))
    vy: RewardTerm = dataclasses.field(default_factory=lambda: RewardTerm(0.15, 0.25))
    z: RewardTerm = dataclasses.field(default_factory=lambda: RewardTerm(0.15, 0.05))
    yaw_rate: RewardTerm = dataclasses.field(default_factory=lambda: RewardTerm(0.15, 0.3))
    torque: RewardTerm = dataclasses.field(default_factory=lambda: RewardTerm(0.05, 60.0))
    motor_velocity: RewardTerm = dataclasses.field(default_factory=lambda: RewardTerm(0.05, 6.0))
    foot_slip: RewardTerm = dataclasses.field(default_factory=lambda: RewardTerm(0.1, 0.3))
    orientation: RewardTerm = dataclasses.field(default_factory=lambda: RewardTerm(0.1, 0.1))
    action_rate: RewardTerm = dataclasses.field(default_factory=lambda: RewardTerm(0.05, 0.05))

    def validate(self) -> None:
        for name in REWARD_TERMS:
            term = getattr(self, name)
            if term.weight < 0.0 or term.scale <= 0.0:
                raise ValueError(f"reward term {name}: weight must be >= 0 and scale > 0; got "
                                 f"weight {term.weight}, scale {term.scale}")
        total = sum(getattr(self, name).weight for name in REWARD_TERMS)
        if not math.isclose(total, 1.0, abs_tol=1e-6):
            raise ValueError(f"reward weights must sum to 1; they sum to {total:.6f}")


@dataclasses.dataclass
class WalkingEnvConfig:
    """The environment: policy checkpoint (observation, normalisation, PD gains), plant,
    episodes and reward.

    Attributes:
      policy: checkpoint whose observation, statistics and PD gains are used.
      time_step: s, the training plant's step (the policy is evaluated on
        Cassie's standard 0.5 ms plant).
      leg_contact: the legs collide with each other (``CassieConfig.leg_contact``).
      episode_duration: s before truncation.
      command_hold: s each random command is held.
      command_box: where commands are drawn (vx, vy m/s, z m, yaw rate rad/s).
      action_limit: bound of the normalised action space (network output units).
    """

    policy: str = "models/policies/mlp_walking"
    time_step: float = 0.002
    leg_contact: bool = True
    episode_duration: float = 10.0
    command_hold: float = 2.5
    command_box: CommandBox = dataclasses.field(default_factory=lambda: CommandBox(
        low=[-0.5, -0.3, 0.8, -0.6], high=[1.0, 0.3, 1.0, 0.6], edge_share=0.25))
    action_limit: float = 5.0
    reward: RewardConfig = dataclasses.field(default_factory=RewardConfig)

    def validate(self) -> None:
        self.command_box.validate()
        self.reward.validate()
        for name in ("time_step", "episode_duration", "command_hold", "action_limit"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"WalkingEnvConfig.{name} must be > 0; got "
                                 f"{getattr(self, name)}")


def reward_terms(config: RewardConfig, errors: dict[str, float]) -> dict[str, float]:
    """Each term's weighted kernel ``weight * exp(-(error / scale)^2)``."""
    return {name: getattr(config, name).weight
            * math.exp(-(errors[name] / getattr(config, name).scale) ** 2) for name in REWARD_TERMS}


class _EpisodeAborted(Exception):
    """Raised in the simulation thread to end an episode the agent abandons (a reset)."""


class CassieWalkingEnv(gymnasium.Env):
    """Cassie under an exploring walking policy (see the module docstring).

    ``info`` of each step holds ``reward_terms`` (the weighted terms),
    ``command`` (the raw command, 4), ``measured_outputs`` (4) and, at a
    fall, ``fall_reason``.
    """

    metadata = {"render_modes": []}

    def __init__(self, config: WalkingEnvConfig | None = None):
        super().__init__()
        self.config = config or WalkingEnvConfig()
        self.config.validate()
        model = load_policy(self.config.policy)
        spec = model.spec
        if model.network.uses_encoder:
            raise ValueError(f"{self.config.policy}: a CNN-encoder policy cannot be the RL "
                             f"actor (its encoder history is not part of the flat observation); "
                             f"use an MLP checkpoint")
        network = model.network
        self._observation_mean = network.observation_mean.numpy().astype(float)
        self._observation_std = network.observation_std.numpy().astype(float)
        self._action_mean = network.action_mean.numpy().astype(float)
        self._action_std = network.action_std.numpy().astype(float)
        self.policy_period = spec.policy_period
        self._plant_step = self.config.time_step
        gains = {joint: JointPdGains(*kp_kd) for joint, kp_kd in (spec.pd_gains or {}).items()}
        cassie_config = CassieConfig(pd_gains=gains, time_step=self.config.time_step,
                                     leg_contact=self.config.leg_contact)
        builder = DiagramBuilder()
        self._cassie = AddCassie(builder, cassie_config)
        plant = self._cassie.plant
        self._command = builder.AddNamedSystem("command", TrajectorySource(
            PiecewisePolynomial.ZeroOrderHold([0.0, 1.0], np.zeros((4, 2)))))
        self._policy = builder.AddNamedSystem(
            "policy", WalkingPolicy(plant, model, action_source=self._action_source))
        builder.Connect(self._command.get_output_port(), self._policy.GetInputPort("command"))
        builder.Connect(self._cassie.state_output, self._policy.GetInputPort("cassie_state"))
        AddMotorTargetsToCassie(builder, self._cassie,
                                self._policy.GetOutputPort("motor_position_targets"))
        self._diagram = builder.Build()
        self._simulator = Simulator(self._diagram)
        self._monitor = FallMonitor(self._diagram, self._cassie)
        self._simulator.set_monitor(self._monitor)
        root = self._simulator.get_mutable_context()
        self._default_context = root.Clone()
        self._plant_context = plant.GetMyContextFromRoot(root)
        self._policy_context = self._policy.GetMyContextFromRoot(root)
        self._outputs_context = self._cassie.outputs.GetMyContextFromRoot(root)
        self._pelvis = plant.GetBodyByName(names.PELVIS_BODY)
        self._feet = [plant.GetBodyByName(f"{side}_foot") for side in ("left", "right")]
        self._motor_velocity_index = [plant.GetJointByName(j).velocity_start()
                                      for j in names.MOTOR_JOINTS]
        size = spec.observation.observation_size
        self._observation_fields = [(f["name"], f["offset"], f["size"])
                                    for f in layout_description(spec.observation)["fields"]]
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (size,), np.float32)
        limit = self.config.action_limit
        self.action_space = gymnasium.spaces.Box(-limit, limit, (len(self._action_mean),),
                                                 np.float32)
        self._rng = np.random.default_rng()
        self._previous_targets = None
        self._to_agent: queue.Queue = queue.Queue()
        self._to_simulation: queue.Queue = queue.Queue()
        self._thread: threading.Thread | None = None
        self._tick: PolicyTick | None = None
        self._schedule = np.zeros((0, 4))

    # The simulation runs a whole episode in one AdvanceTo on its own thread;
    # the policy's action source hands each tick to the agent and waits for
    # its targets, so the agent acts on exactly what the tick observed.
    def _action_source(self, tick: PolicyTick) -> np.ndarray:
        self._to_agent.put(("tick", tick))
        targets = self._to_simulation.get()
        if targets is None:
            raise _EpisodeAborted()
        return targets

    def _simulate_episode(self) -> None:
        try:
            self._monitor.advance(self._simulator,
                                  self.config.episode_duration + 0.5 * self.policy_period)
            self._to_agent.put(("end", None))
        except FallDetected:
            self._to_agent.put(("fall", self._monitor.reason))
        except BaseException as error:  # the agent thread re-raises it
            if isinstance(error, _EpisodeAborted) or isinstance(error.__cause__,
                                                                 _EpisodeAborted):
                self._to_agent.put(("aborted", None))
            elif "_EpisodeAborted" in str(error):
                self._to_agent.put(("aborted", None))
            else:
                self._to_agent.put(("error", error))

    def _stop_episode(self) -> None:
        if self._thread is not None and self._thread.is_alive():
            self._to_simulation.put(None)
            while self._to_agent.get()[0] not in ("aborted", "end", "fall", "error"):
                self._to_simulation.put(None)
            self._thread.join()
        self._thread = None

    def normalise_observation(self, observation: np.ndarray) -> np.ndarray:
        return ((observation - self._observation_mean) / self._observation_std).astype(np.float32)

    def targets_from_action(self, action) -> np.ndarray:
        """Motor position targets (10, rad) of a normalised action."""
        action = np.clip(np.asarray(action, dtype=float), -self.config.action_limit,
                         self.config.action_limit)
        return self._action_mean + self._action_std * action

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self._stop_episode()
        root = self._simulator.get_mutable_context()
        root.SetTimeStateAndParametersFrom(self._default_context)
        self._monitor.reset()
        holds = int(math.ceil(self.config.episode_duration / self.config.command_hold)) + 1
        self._schedule = self.config.command_box.sample(self._rng, holds)
        times = np.arange(holds + 1) * self.config.command_hold
        self._command.UpdateTrajectory(PiecewisePolynomial.ZeroOrderHold(
            times, np.vstack([self._schedule, self._schedule[-1]]).T))
        self._simulator.Initialize()
        self._previous_targets = None
        self._thread = threading.Thread(target=self._simulate_episode, daemon=True)
        self._thread.start()
        kind, self._tick = self._to_agent.get()
        if kind != "tick":
            raise RuntimeError(f"CassieWalkingEnv: the episode ended before its first tick "
                               f"({kind}: {self._tick})")
        return self.normalise_observation(self._tick.observation), {}

    def step(self, action):
        targets = self.targets_from_action(action)
        tick = self._tick
        self._to_simulation.put(targets)
        kind, payload = self._to_agent.get()
        if kind == "error":
            raise payload
        info = {"command": self._schedule[min(int(tick.ticks * self.policy_period
                                                  / self.config.command_hold + 1e-9),
                                              len(self._schedule) - 1)].copy()}
        if kind == "fall":
            self._thread.join()
            info.update(fall_reason=payload, reward_terms={n: 0.0 for n in REWARD_TERMS},
                        measured_outputs=self._measured_outputs())
            return self.normalise_observation(tick.observation), 0.0, True, False, info
        errors = self._errors(tick.command, targets)
        terms = reward_terms(self.config.reward, errors)
        self._previous_targets = targets
        info.update(reward_terms=terms, measured_outputs=self._measured_outputs())
        next_tick = tick if kind == "end" else payload
        observation = self.normalise_observation(next_tick.observation)
        fault = self.non_finite_field(observation, terms)
        if fault is not None:  # the episode ends; the learner stops on info["non_finite"]
            self._stop_after_fault(kind)
            info.update(non_finite=fault, reward_terms={n: 0.0 for n in REWARD_TERMS})
            return np.zeros_like(observation), 0.0, True, False, info
        if kind == "end":  # no tick left in the episode
            self._thread.join()
            return observation, float(sum(terms.values())), False, True, info
        self._tick = payload
        truncated = (self._tick.ticks + 1) * self.policy_period > \
            self.config.episode_duration + 1e-9
        return observation, float(sum(terms.values())), False, truncated, info

    def non_finite_field(self, observation: np.ndarray, terms: dict[str, float]) -> str | None:
        """'observation field <name>' or 'reward term <name>' of the first non-finite value
        (normalised observation, reward terms), or None when every value is finite."""
        if np.all(np.isfinite(observation)) and all(map(math.isfinite, terms.values())):
            return None
        for name, offset, size in self._observation_fields:
            if not np.all(np.isfinite(observation[offset:offset + size])):
                return f"observation field '{name}'"
        for name, value in terms.items():
            if not math.isfinite(value):
                return f"reward term '{name}'"
        return None

    def _stop_after_fault(self, kind: str) -> None:
        if kind == "end":
            self._thread.join()
            self._thread = None
        else:
            self._stop_episode()

    def close(self) -> None:
        self._stop_episode()

    def _measured_outputs(self) -> np.ndarray:
        return self._cassie.measured_outputs.Eval(self._outputs_context).copy()

    def _errors(self, command: np.ndarray, targets: np.ndarray) -> dict[str, float]:
        plant, ctx = self._cassie.plant, self._plant_context
        y = self._measured_outputs()
        errors = {name: float(y[i] - command[i]) for i, name in enumerate(TRACKING_TERMS)}
        torque = plant.get_net_actuation_output_port().Eval(ctx)
        errors["torque"] = float(np.sqrt(np.mean(torque ** 2)))
        v = plant.GetVelocities(ctx)
        errors["motor_velocity"] = float(np.sqrt(np.mean(v[self._motor_velocity_index] ** 2)))
        contacts = plant.get_contact_results_output_port().Eval(ctx)
        on_ground = set()
        for i in range(contacts.num_point_pair_contacts()):
            info = contacts.point_pair_contact_info(i)
            on_ground.update({info.bodyA_index(), info.bodyB_index()})
        errors["foot_slip"] = float(sum(
            np.linalg.norm(plant.EvalBodySpatialVelocityInWorld(ctx, foot).translational()[:2])
            for foot in self._feet if foot.index() in on_ground))
        errors["orientation"] = float(pelvis_tilt(
            plant.EvalBodyPoseInWorld(ctx, self._pelvis).rotation().matrix()))
        previous = targets if self._previous_targets is None else self._previous_targets
        errors["action_rate"] = float(np.sqrt(np.mean((targets - previous) ** 2)))
        return errors

    def network_action(self) -> np.ndarray:
        """The checkpoint network's own normalised action at the current observation."""
        return (self._policy.infer(self._tick.observation, None) - self._action_mean) \
            / self._action_std
