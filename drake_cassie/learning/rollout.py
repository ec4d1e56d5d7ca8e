"""Rollouts for behaviour cloning and DAgger, and their parallel collection.

A rollout diagram holds Cassie, the expert, and who drives::

    command (ZOH) --+--> expert ----------------------+--> expert_targets (logged)
                    |                                  |
    cassie_state ---+                  (expert drives) +--> (+ action noise) --+
                    |                                                          +--> joint PD
                    +--> WalkingPolicy (network drives; expert in shadow) -----+

Either the expert drives, its targets plus Gaussian noise sent to the plant
(behaviour cloning with noise injection), or a network drives and the
expert runs "in shadow": it receives the same state and command, so it
keeps its own internal state (gait timers, filters) along the network's
trajectory, and its targets are only logged -- the DAgger relabelling.

Logged for every policy tick t_k = k * policy_period: the plant state x_k
and command c_k the actors saw at the tick, and the targets applied and
proposed by the expert after it. The state and command are sampled by
zero-order holds ticking with the actors (a discrete system at t_k sees the
plant state *after* the plant's own step at t_k, while a publish at t_k sees
it before that step, so logging the plant's port directly would be one
plant step early); the logs are read at tick k + 1, when every discrete
system's value from tick k is visible. A fall (``FallMonitor``) ends the
rollout; the ticks before it are kept.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Iterable

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import (Adder, LogVectorOutput, MatrixGain, Multiplexer,
                                        TrajectorySource, VectorLogSink, ZeroOrderHold)
from pydrake.trajectories import PiecewisePolynomial

from drake_cassie import names
from drake_cassie.diagrams import AddMotorTargetsToCassie
from drake_cassie.learning.experts import make_expert
from drake_cassie.policy.checkpoint import load_policy
from drake_cassie.policy.observation import ACTION_SIZE
from drake_cassie.parallel import WorkerPool
from drake_cassie.policy.walking_policy import WalkingPolicy
from drake_cassie.robot.cassie_plant import AddCassie, CassieConfig, CassieHandles
from drake_cassie.robot.fall_detection import FallMonitor


class ActionNoise(LeafSystem):
    """Piecewise-constant noise: after tick k it outputs ``table[k]`` (rad).

    ::

        ActionNoise --> noise (10)
    """

    def __init__(self, table: np.ndarray, period: float):
        super().__init__()
        self._table = np.asarray(table, dtype=float)
        if self._table.ndim != 2 or self._table.shape[1] != ACTION_SIZE:
            raise ValueError(f"noise table: expected shape (ticks, {ACTION_SIZE}), "
                             f"received {self._table.shape}")
        self._period = period
        self._noise_index = self.DeclareDiscreteState(ACTION_SIZE)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._update)
        self.DeclareStateOutputPort("noise", self._noise_index)

    def _update(self, context, discrete_state):
        tick = min(int(round(context.get_time() / self._period)), len(self._table) - 1)
        discrete_state.get_mutable_vector(self._noise_index).SetFromVector(self._table[tick])


@dataclasses.dataclass
class RolloutTask:
    """Everything one rollout needs (picklable, so a worker process can run it).

    Attributes:
      iteration, index: where the rollout belongs (iteration of the run,
        index within it).
      expert: expert name (see ``learning.experts``).
      cassie: plant config.
      policy_period: s between ticks.
      duration: s to simulate (unless Cassie falls first).
      command_times: s, breakpoints of the zero-order-hold command.
      command_values: (len(command_times), 4) commands held from each
        breakpoint.
      action_noise: (ticks, 10) rad added to the expert's targets when it
        drives; None when a network drives.
      driver_checkpoint: path of the network that drives, or None (expert).
      initial_pelvis_velocity: m/s, pelvis-origin velocity in the world at
        t = 0 (from the home posture at rest otherwise).
      expert_share: when a network drives, the plant gets
        expert_share * expert + (1 - expert_share) * network targets (DAgger's
        beta mixing); 0 is the network alone. The logged applied_targets
        (the dataset's past actions) are then the mixed targets, while the
        driving network's own history holds its unmixed outputs.
    """

    iteration: int
    index: int
    expert: str
    cassie: CassieConfig
    policy_period: float
    duration: float
    command_times: np.ndarray
    command_values: np.ndarray
    action_noise: np.ndarray | None = None
    driver_checkpoint: str | None = None
    initial_pelvis_velocity: np.ndarray = dataclasses.field(
        default_factory=lambda: np.zeros(3))
    expert_share: float = 0.0

    @property
    def driver(self) -> str:
        return "expert" if self.driver_checkpoint is None else "policy"


@dataclasses.dataclass
class RolloutData:
    """Ticks of one rollout (K of them) and how it ended.

    Attributes:
      times: (K,) s, tick times.
      plant_states: (K, nx) plant state at each tick.
      commands: (K, 4) command at each tick.
      applied_targets: (K, 10) rad, targets that drove the plant after each tick.
      expert_targets: (K, 10) rad, the expert's targets after each tick (labels).
      fell_at: s, when Cassie fell, or None.
      fall_reason: the fall monitor's reason, or None.
      wall_time: s of wall time the simulation took.
    """

    iteration: int
    index: int
    driver: str
    times: np.ndarray
    plant_states: np.ndarray
    commands: np.ndarray
    applied_targets: np.ndarray
    expert_targets: np.ndarray
    fell_at: float | None
    fall_reason: str | None
    wall_time: float

    @property
    def num_samples(self) -> int:
        return len(self.times)


def command_trajectory(times: np.ndarray, values: np.ndarray) -> PiecewisePolynomial:
    """Zero-order hold through (times, values); the last value holds on."""
    times = np.asarray(times, dtype=float)
    values = np.asarray(values, dtype=float)
    # A ZOH through N breakpoints has N - 1 segments; one more breakpoint
    # gives the last value its own segment (held on past the end as well).
    times = np.append(times, times[-1] + 1.0)
    values = np.vstack([values, values[-1]])
    return PiecewisePolynomial.ZeroOrderHold(times, values.T)


@dataclasses.dataclass
class RolloutDiagram:
    """A rollout's diagram, its parts, and the per-tick loggers (keyed like RolloutData)."""

    diagram: Diagram
    cassie: CassieHandles
    expert: LeafSystem
    driver: LeafSystem
    loggers: dict[str, VectorLogSink]


def MakeRolloutDiagram(task: RolloutTask) -> RolloutDiagram:
    """The diagram of one rollout (see the module docstring)."""
    builder = DiagramBuilder()
    cassie = AddCassie(builder, task.cassie)
    plant = cassie.plant
    expert = builder.AddNamedSystem("expert", make_expert(task.expert, plant, task.policy_period))
    command = builder.AddNamedSystem(
        "command", TrajectorySource(command_trajectory(task.command_times, task.command_values)))
    builder.Connect(command.get_output_port(), expert.GetInputPort("command"))
    builder.Connect(cassie.state_output, expert.GetInputPort("cassie_state"))
    if task.driver_checkpoint is None:
        noise_table = (np.zeros((1, ACTION_SIZE)) if task.action_noise is None
                       else task.action_noise)
        noise = builder.AddNamedSystem("action_noise",
                                       ActionNoise(noise_table, task.policy_period))
        driver = builder.AddNamedSystem("noisy_expert_targets", Adder(2, ACTION_SIZE))
        builder.Connect(expert.GetOutputPort("motor_position_targets"), driver.get_input_port(0))
        builder.Connect(noise.get_output_port(), driver.get_input_port(1))
        applied = driver.get_output_port()
    else:
        model = load_policy(task.driver_checkpoint)
        if abs(model.spec.policy_period - task.policy_period) > 1e-12:
            raise ValueError(f"driver policy ticks every {model.spec.policy_period} s; the "
                             f"rollout expects {task.policy_period} s")
        driver = builder.AddNamedSystem("policy", WalkingPolicy(plant, model))
        builder.Connect(command.get_output_port(), driver.GetInputPort("command"))
        builder.Connect(cassie.state_output, driver.GetInputPort("cassie_state"))
        applied = driver.GetOutputPort("motor_position_targets")
        if task.expert_share > 0.0:
            identity = np.eye(ACTION_SIZE)
            mix = builder.AddNamedSystem("mixed_targets", MatrixGain(
                np.hstack([task.expert_share * identity,
                           (1.0 - task.expert_share) * identity])))
            expert_and_policy = builder.AddNamedSystem("expert_and_policy_targets",
                                                       Multiplexer([ACTION_SIZE, ACTION_SIZE]))
            builder.Connect(expert.GetOutputPort("motor_position_targets"),
                            expert_and_policy.get_input_port(0))
            builder.Connect(applied, expert_and_policy.get_input_port(1))
            builder.Connect(expert_and_policy.get_output_port(), mix.get_input_port())
            applied = mix.get_output_port()
    AddMotorTargetsToCassie(builder, cassie, applied)
    nx = plant.num_positions() + plant.num_velocities()
    samples = {}
    for key, port, size in (("plant_states", cassie.state_output, nx),
                            ("commands", command.get_output_port(), 4)):
        samples[key] = builder.AddNamedSystem(f"{key}_at_ticks",
                                              ZeroOrderHold(task.policy_period, size))
        builder.Connect(port, samples[key].get_input_port())
    loggers = {}
    for key, port in (("plant_states", samples["plant_states"].get_output_port()),
                      ("commands", samples["commands"].get_output_port()),
                      ("applied_targets", applied),
                      ("expert_targets", expert.GetOutputPort("motor_position_targets"))):
        loggers[key] = LogVectorOutput(port, builder, publish_period=task.policy_period)
        loggers[key].set_name(f"{key}_log")
    diagram = builder.Build()
    diagram.set_name("rollout")
    return RolloutDiagram(diagram, cassie, expert, driver, loggers)


def run_rollout(task: RolloutTask) -> RolloutData:
    """Simulate one rollout and return its ticks (the ticks before a fall, if it falls)."""
    built = MakeRolloutDiagram(task)
    simulator = Simulator(built.diagram)
    root = simulator.get_mutable_context()
    plant = built.cassie.plant
    plant_context = plant.GetMyContextFromRoot(root)
    pelvis = plant.GetBodyByName(names.PELVIS_BODY)
    v = plant.GetVelocities(plant_context)
    linear = pelvis.floating_velocities_start_in_v() + 3  # v_WP_W follows w_WP_W
    v[linear:linear + 3] = task.initial_pelvis_velocity
    plant.SetVelocities(plant_context, v)
    monitor = FallMonitor(built.diagram, built.cassie)
    simulator.set_monitor(monitor)
    start = time.perf_counter()
    simulator.Initialize()
    try:
        simulator.AdvanceTo(task.duration)
    except RuntimeError:
        if monitor.fall_time is None:
            raise
    wall = time.perf_counter() - start
    logs = {k: logger.FindLog(root) for k, logger in built.loggers.items()}
    times = logs["plant_states"].sample_times()
    expected = task.policy_period * np.arange(len(times))
    if not np.allclose(times, expected, rtol=0, atol=1e-9):
        raise RuntimeError(f"rollout logs are not at the policy ticks: {times[:5]}...")
    # Sample k + 1 holds what tick k saw and did; sample 0 precedes every tick.
    data = {k: log.data().T[1:].copy() for k, log in logs.items()}
    return RolloutData(
        iteration=task.iteration, index=task.index, driver=task.driver,
        times=times[:-1].copy(), plant_states=data["plant_states"],
        commands=data["commands"], applied_targets=data["applied_targets"],
        expert_targets=data["expert_targets"],
        fell_at=monitor.fall_time, fall_reason=monitor.reason, wall_time=wall)


class RolloutCollector:
    """Runs rollouts on a :class:`drake_cassie.parallel.WorkerPool` of ``num_workers``
    processes kept across iterations (each builds its own diagrams).

    With ``num_workers <= 1`` they run in this process. Use as a context
    manager so the worker pool is shut down.
    """

    def __init__(self, num_workers: int = 2):
        self.num_workers = num_workers
        self._pool = WorkerPool(max(1, num_workers))

    def __enter__(self) -> "RolloutCollector":
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self.terminate() if exc_type is not None else self.close()

    def close(self) -> None:
        """Let the workers finish and stop them."""
        self._pool.close()

    def terminate(self) -> None:
        """Stop the workers now (after an error or an interrupt)."""
        self._pool.terminate()

    def run(self, tasks: list[RolloutTask], *, progress=None) -> list[RolloutData]:
        """Run ``tasks``; their data in task order. ``progress(iterator, total)`` wraps results."""
        progress = progress or (lambda iterable, total: iterable)
        results: Iterable[RolloutData] = self._pool.imap(run_rollout, tasks, ordered=False)
        collected = list(progress(results, len(tasks)))
        order = {(t.iteration, t.index): i for i, t in enumerate(tasks)}
        return sorted(collected, key=lambda r: order[(r.iteration, r.index)])
