"""The learned walking policy as a Drake actor.

::

    command [vx_d, vy_d, z_d, yaw_rate_d] --+
      (heading-frame m/s, m/s, m, rad/s)    |
    cassie_state (plant state, q then v) ---+--> WalkingPolicy --> motor_position_targets
                                                                  (10, rad, MOTOR_JOINTS)

Every ``policy_period`` seconds (periodic discrete update, offset 0) it
forms the observation of :mod:`drake_cassie.policy.observation`, runs the
network, holds the new targets in discrete state and pushes the (state,
action) pair into its history, also discrete state; an initialisation
event resets a tick counter, and the first tick pads the history with its
state and the nominal posture and starts the reference heading at its yaw
(all discrete state). Commands outside the policy's training box
(:func:`policy_command_box`) are clipped to it, with a warning logged once
per channel, as the walking expert does. A policy trained on the shaped command
(``ObservationConfig.command_slew_limits``) keeps the slew-rate limited
command in discrete state too, from rest at the first tick's pelvis height,
and observes it (and integrates its yaw rate) in place of the raw one; one
with ``tracking_integrals`` keeps its two tracking-error integrals there. So
a Simulator run is reproducible, and re-initialising the context
(``Simulator.Initialize``) starts the policy afresh.

Inference is deterministic: the network is in eval mode, runs under
``torch.inference_mode()`` (no autograd) on one thread
(``torch.set_num_threads(1)``, process-wide, set at construction and
checked every tick), through
:class:`~drake_cassie.policy.networks.SingleSampleInference`, a snapshot of
the weights taken at construction (train the network, then build the
system).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
from typing import Callable

import numpy as np
import torch
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context, LeafSystem

from drake_cassie import names
from drake_cassie.control.command_shaping import command_at_rest, slew_limit_step
from drake_cassie.policy.checkpoint import (CheckpointError, PolicyModel, check_plant_time_step,
                                           load_policy, plant_pd_gains)
from drake_cassie.policy.networks import SingleSampleInference
from drake_cassie.policy.observation import (HEADING_SPEED_INDEX, PAIR_SIZE,
                                             StateFeatureExtractor, flat_observation, gait_clock,
                                             initial_history, limit_heading, push_history,
                                             tracking_integral_step, wrap_angle)

_log = logging.getLogger(__name__)


@dataclasses.dataclass(frozen=True)
class PolicyTick:
    """One policy tick's observation and the bookkeeping its update commits.

    ``observation`` is the raw flat observation, ``encoder_history`` the
    (L, 44) pairs a CNN encoder reads (newest first); ``command`` the
    (shaped, clipped) command observed; ``heading`` (rad) the reference
    heading; ``tracking_integral`` [I_v, I_w] or None; ``state`` the tick's
    state features; ``history`` the buffer before this tick; ``ticks`` the
    ticks before this one.
    """

    observation: np.ndarray
    encoder_history: np.ndarray
    command: np.ndarray
    heading: float
    tracking_integral: np.ndarray | None
    state: np.ndarray
    history: np.ndarray
    ticks: int


def policy_command_box(spec) -> np.ndarray:
    """(4, 2) [low, high] per command channel the policy was trained on (m/s, m/s, m, rad/s).

    The box its sidecar records (``training.command_distribution.command_box``:
    ``{"low": [4], "high": [4]}`` or four [low, high] pairs), else
    ``names.WALKING_COMMAND_BOX``.
    """
    recorded = ((spec.training or {}).get("command_distribution") or {}).get("command_box")
    if recorded is None:
        return np.array(names.WALKING_COMMAND_BOX, dtype=float)
    if isinstance(recorded, dict):
        box = np.column_stack([np.asarray(recorded.get("low"), dtype=float),
                               np.asarray(recorded.get("high"), dtype=float)])
    else:
        box = np.asarray(recorded, dtype=float)
    if box.shape != (4, 2) or not np.all(np.isfinite(box)) or np.any(box[:, 0] > box[:, 1]):
        raise CheckpointError(f"training.command_distribution.command_box should be 4 "
                              f"[low, high] pairs {list(names.COMMAND_CHANNELS)}; "
                              f"received {recorded}")
    return box


class WalkingPolicy(LeafSystem):
    """A PolicyModel driving Cassie through the actor ports.

    Args:
      plant: the Cassie plant (for the state layout and a check of its PD
        gains and time step against the checkpoint's).
      model: the policy (see :func:`~drake_cassie.policy.checkpoint.load_policy`).
      check_plant_gains: raise CheckpointError if the plant's PD gains differ
        from those the policy was trained with.
      action_source: if given, ``action_source(tick) -> targets`` (10, rad)
        chooses each tick's targets from its :class:`PolicyTick` in place of
        the network (a reinforcement-learning actor that explores); the
        observation, history and state bookkeeping stay the policy's.
    """

    def __init__(self, plant: MultibodyPlant, model: PolicyModel, *,
                 check_plant_gains: bool = True,
                 action_source: Callable[[PolicyTick], np.ndarray] | None = None):
        super().__init__()
        self._action_source = action_source
        spec = model.spec
        self._model = model
        self._network = model.network.eval()
        self.policy_period = spec.policy_period
        time_step = plant.time_step()
        if time_step > 0:
            check_plant_time_step(spec.policy_period, time_step)
        if check_plant_gains and spec.pd_gains is not None:
            received = plant_pd_gains(plant)
            for joint in names.MOTOR_JOINTS:
                if not np.allclose(received[joint], spec.pd_gains[joint], rtol=1e-9, atol=0):
                    raise CheckpointError(
                        f"the plant's PD gains on '{joint}' differ from the policy's: expected "
                        f"[kp, kd] = {spec.pd_gains[joint]}, received {received[joint]}")
        torch.set_num_threads(1)
        self._inference = SingleSampleInference(self._network)
        self._features = StateFeatureExtractor(plant)
        self._nominal = np.asarray(spec.nominal_motor_positions, dtype=float)
        self.command_box = policy_command_box(spec)
        self._warned_channels: set[int] = set()
        self._gait_period = spec.observation.gait_period
        self._history_length = spec.observation.history_length
        self._encoder_length = spec.observation.encoder_history_length
        self._buffer_length = spec.observation.buffer_length
        nx = plant.num_positions() + plant.num_velocities()
        self._command_port = self.DeclareVectorInputPort(name="command", size=4)
        self._state_port = self.DeclareVectorInputPort(name="cassie_state", size=nx)
        self._targets_index = self.DeclareDiscreteState(self._nominal)
        self._heading_index = self.DeclareDiscreteState(1)  # reference heading psi (rad)
        self._ticks_index = self.DeclareDiscreteState(1)  # ticks since initialisation
        self._slew_limits = spec.observation.command_slew_limits
        self._heading_error_limit = spec.observation.heading_error_limit
        self._tracking_integrals = spec.observation.tracking_integrals
        # Observed tracking-error integrals [I_v, I_w] (unused without them).
        self._integral_index = self.DeclareDiscreteState(2)
        # The shaped command the policy observes (unused without slew limits).
        self._shaped_command_index = self.DeclareDiscreteState(4)
        self._history_index = self.DeclareDiscreteState(
            np.zeros(max(self._buffer_length, 1) * PAIR_SIZE))
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self.policy_period, offset_sec=0.0,
                                                update=self._update)
        self.DeclareInitializationDiscreteUpdateEvent(update=self._initialize)
        self.DeclareStateOutputPort("motor_position_targets", self._targets_index)

    @property
    def model(self) -> PolicyModel:
        return self._model

    def history(self, context: Context) -> np.ndarray:
        """The (state, action) history buffer (buffer_length, 44), newest first."""
        value = context.get_discrete_state(self._history_index).get_value()
        return np.asarray(value).reshape(-1, PAIR_SIZE)[:self._buffer_length]

    def observed_command(self, context: Context) -> np.ndarray | None:
        """The shaped command the last tick observed (4), or None for a raw-command policy."""
        if self._slew_limits is None:
            return None
        return np.asarray(context.get_discrete_state(self._shaped_command_index).get_value()).copy()

    def ticks(self, context: Context) -> int:
        """Policy ticks since the context was initialised."""
        return int(context.get_discrete_state(self._ticks_index).GetAtIndex(0))

    def _initialize(self, context, discrete_state):
        # The history and heading reference start at the first tick, from the
        # state seen there (at t = 0 that is after the plant's first step).
        discrete_state.get_mutable_vector(self._ticks_index).SetAtIndex(0, 0.0)
        discrete_state.get_mutable_vector(self._targets_index).SetFromVector(self._nominal)

    def infer(self, observation: np.ndarray, encoder_history: np.ndarray | None) -> np.ndarray:
        """Network forward pass on one raw observation (and encoder history): targets (rad)."""
        if torch.get_num_threads() != 1:
            torch.set_num_threads(1)
        with torch.inference_mode():
            obs = torch.from_numpy(observation.astype(np.float32))
            hist = None
            if self._network.uses_encoder:
                hist = torch.from_numpy(encoder_history.astype(np.float32))
            return self._inference(obs, hist).numpy().astype(float)

    def clip_command(self, command) -> np.ndarray:
        """The command clipped to the training box; warns once per clipped channel."""
        command = np.asarray(command, dtype=float)
        clipped = np.clip(command, self.command_box[:, 0], self.command_box[:, 1])
        for i in np.flatnonzero(clipped != command):
            if i not in self._warned_channels:
                self._warned_channels.add(int(i))
                _log.warning("WalkingPolicy: command %s = %.3f outside the training box "
                             "[%.2f, %.2f]: clipped", names.COMMAND_CHANNELS[i], command[i],
                             *self.command_box[i])
        return clipped

    def observe(self, context: Context) -> PolicyTick:
        """What the tick at this context's time observes (nothing is changed).

        The periodic update calls it and then acts on it (its state input
        then holds the plant state after the plant's own step at this time).
        """
        command = self._command_port.Eval(context)
        if not math.isfinite(command.sum()):  # any NaN or inf makes the sum non-finite
            raise ValueError(f"WalkingPolicy: command is not finite: {command}")
        command = self.clip_command(command)
        x = self._state_port.Eval(context)
        state = self._features(x)
        yaw = self._features.yaw(x)
        ticks = self.ticks(context)
        if ticks == 0:
            history = initial_history(state, self._nominal, self._buffer_length)
            heading = yaw
        else:
            history = self.history(context)
            heading = context.get_discrete_state(self._heading_index).GetAtIndex(0)
        if self._slew_limits is not None:
            shaped = (command_at_rest(self._features.pelvis_height(x)) if ticks == 0 else
                      context.get_discrete_state(self._shaped_command_index).get_value())
            command = slew_limit_step(shaped, command, self._slew_limits, self.policy_period)
        heading = limit_heading(heading + self.policy_period * command[3], yaw,
                                self._heading_error_limit)
        heading_error = np.array([wrap_angle(yaw - heading)])
        integral = None
        if self._tracking_integrals is not None:
            integral = tracking_integral_step(
                np.zeros(2) if ticks == 0 else
                context.get_discrete_state(self._integral_index).get_value(),
                command, state[HEADING_SPEED_INDEX], self._features.yaw_rate(x),
                self.policy_period, self._tracking_integrals)
        clock = gait_clock(context.get_time(), self._gait_period)
        observation = flat_observation(command, heading_error, clock, state, history,
                                       self._history_length, integral)
        return PolicyTick(observation, history[:self._encoder_length], command, heading,
                          integral, state, history, ticks)

    def _update(self, context, discrete_state):
        tick = self.observe(context)
        if self._action_source is None:
            targets = self.infer(tick.observation, tick.encoder_history)
        else:
            targets = np.asarray(self._action_source(tick), dtype=float)
        if targets.shape != (len(self._nominal),) or not math.isfinite(targets.sum()):
            raise ValueError(f"WalkingPolicy: the actor returned targets {targets} at "
                             f"t = {context.get_time():.3f} s; expected "
                             f"{len(self._nominal)} finite values (rad)")
        if self._slew_limits is not None:
            discrete_state.get_mutable_vector(self._shaped_command_index).SetFromVector(
                tick.command)
        if tick.tracking_integral is not None:
            discrete_state.get_mutable_vector(self._integral_index).SetFromVector(
                tick.tracking_integral)
        discrete_state.get_mutable_vector(self._targets_index).SetFromVector(targets)
        discrete_state.get_mutable_vector(self._heading_index).SetAtIndex(0, tick.heading)
        discrete_state.get_mutable_vector(self._ticks_index).SetAtIndex(0, tick.ticks + 1.0)
        if self._buffer_length > 0:
            discrete_state.get_mutable_vector(self._history_index).SetFromVector(
                push_history(tick.history, tick.state, targets).ravel())


def policy_actor(policy: PolicyModel | str | os.PathLike, **kwargs):
    """An actor factory ``make_actor(plant) -> WalkingPolicy`` (for ``MakeCassieWalker``).

    ``policy`` is a PolicyModel or a checkpoint path (loaded once, here).
    """
    model = policy if isinstance(policy, PolicyModel) else load_policy(policy)
    return lambda plant: WalkingPolicy(plant, model, **kwargs)
