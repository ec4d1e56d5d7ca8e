"""Simulated walking runs: Cassie under an actor, driven by a command schedule.

The building block of every walking study (evaluation, excitation for
identification, pushes): ``run_walking(actor_spec, times, commands, ...)``
simulates the closed loop from the standing fixed point, logs the
command and the measured outputs at ``log_period``, stops at a fall
(``FallMonitor``) and returns a :class:`WalkingRun` that keeps what was
simulated before the fall.

Actor specs (strings, so runs can go to worker processes) are the Cassie
walker specs of :mod:`drake_cassie.walkers` (the one parser):
  ``expert``             the model-based WalkingController, default config;
  ``expert:{json}``      with WalkingControllerConfig overrides, e.g.
                         ``expert:{"sagittal_feedback_scale": 0.6}``;
  ``policy:<checkpoint>`` a learned WalkingPolicy.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Callable

import numpy as np
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_cassie import names, records, walkers
from drake_cassie.diagrams import AddActuatedCassie
from drake_cassie.robot.cassie_plant import CassieConfig
from drake_cassie.robot.fall_detection import FallDetected, FallMonitor


@dataclasses.dataclass
class WalkingRun:
    """Logged run: time (s), command (N x 4), measured outputs (N x 4), pose (N x 3)."""

    actor: str
    time: np.ndarray
    command: np.ndarray
    measured_outputs: np.ndarray
    pose_world: np.ndarray
    duration: float
    fell_at: float | None
    fall_reason: str | None
    wall_time: float

    @property
    def real_time_factor(self) -> float:
        simulated = self.time[-1] if len(self.time) else 0.0
        return float(simulated / self.wall_time) if self.wall_time > 0 else float("nan")

    ARRAYS = ("time", "command", "measured_outputs", "pose_world")

    def save(self, stem, *, seed: int | None = None, config=None) -> None:
        """The run record ``stem``.npz / ``stem``.json (:func:`drake_cassie.records.write_run`);
        ``seed`` and ``config`` say what the run was asked to do."""
        sidecar = records.run_sidecar(
            actor=self.actor, actor_sha256=walkers.walker_sha256(self.actor), seed=seed,
            config=config, wall_time=self.wall_time,
            outcome=("completed" if self.fell_at is None
                     else f"fell at t = {self.fell_at:.2f} s: {self.fall_reason}"),
            duration=self.duration, fell_at=self.fell_at, fall_reason=self.fall_reason,
            real_time_factor=self.real_time_factor)
        records.write_run(stem, {name: getattr(self, name) for name in self.ARRAYS}, sidecar)

    @classmethod
    def load(cls, stem) -> "WalkingRun":
        arrays, sidecar = records.read_run(stem)
        return cls(**{name: arrays[name] for name in cls.ARRAYS},
                   **{name: sidecar[name] for name in ("actor", "duration", "fell_at",
                                                       "fall_reason", "wall_time")})


def make_actor_factory(spec: str) -> tuple[Callable, CassieConfig]:
    """Actor factory ``make_actor(plant)`` and the plant config it acts through.

    ``spec`` is a Cassie walker spec of :mod:`drake_cassie.walkers`
    (``expert``, ``expert:{json}``, ``policy:<checkpoint>``); the one parser
    is :func:`drake_cassie.walkers.parse_walker_spec`.
    """
    return walkers.make_actor_factory(spec)


class PelvisPush(LeafSystem):
    """A horizontal force (N, world frame) on the pelvis during [start, start + duration)."""

    def __init__(self, plant, force_W, start: float, duration: float):
        super().__init__()
        self._body = plant.GetBodyByName(names.PELVIS_BODY).index()
        self._force = np.asarray(force_W, dtype=float)
        self._start, self._end = start, start + duration
        self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc)

    def _calc(self, context, output):
        force = ExternallyAppliedSpatialForce()
        force.body_index = self._body
        on = self._start <= context.get_time() < self._end
        force.F_Bq_W = SpatialForce(np.zeros(3), self._force if on else np.zeros(3))
        output.set_value([force])


@dataclasses.dataclass
class WalkingSimulation:
    """A closed loop ready to advance: Cassie under an actor, following a command schedule."""

    simulator: Simulator
    diagram: object
    actuated: object  # ActuatedCassie handles (cassie, actor)
    monitor: FallMonitor
    schedule: PiecewisePolynomial  # the zero-order-hold command schedule
    visualizer: object | None


def build_walking_simulation(actor_spec: str, times, commands, *, push=None, meshcat=None,
                             start: str | None = None,
                             leg_contact: bool | None = None,
                             time_step: float | None = None) -> WalkingSimulation:
    """The closed loop of :func:`run_walking`, initialised at its start and not yet advanced.

    ``leg_contact`` and ``time_step`` (s) override the actor's plant config
    (``CassieConfig.leg_contact``: the legs collide with each other;
    ``CassieConfig.time_step``: the plant's discrete step).
    """
    times = np.asarray(times, dtype=float)
    commands = np.asarray(commands, dtype=float)
    if commands.ndim != 2 or commands.shape[1] != 4 or len(times) != len(commands):
        raise ValueError(f"commands must be (K, 4) matching times (K,); got {commands.shape} "
                         f"and {times.shape}")
    if not np.all(np.isfinite(commands)):
        raise ValueError("commands contain non-finite values")
    make_actor, cassie_config = make_actor_factory(actor_spec)
    if leg_contact is not None:
        cassie_config.leg_contact = leg_contact
    if time_step is not None:
        if not (math.isfinite(time_step) and time_step > 0.0):
            raise ValueError(f"time_step must be a finite number of seconds > 0; "
                             f"received {time_step}")
        cassie_config.time_step = time_step
    builder = DiagramBuilder()
    actuated = AddActuatedCassie(builder, cassie_config, make_actor)
    schedule = PiecewisePolynomial.ZeroOrderHold(times, commands.T)
    source = builder.AddNamedSystem("command_schedule", TrajectorySource(schedule))
    builder.Connect(source.get_output_port(), actuated.actor.GetInputPort("command"))
    if push is not None:
        pusher = builder.AddNamedSystem("pelvis_push", PelvisPush(actuated.cassie.plant, *push))
        builder.Connect(pusher.get_output_port(),
                        actuated.cassie.plant.get_applied_spatial_force_input_port())
    visualizer = None
    if meshcat is not None:
        from drake_cassie.diagrams import AddMeshcatVisualizer
        visualizer = AddMeshcatVisualizer(builder, actuated.cassie, meshcat)
    diagram = builder.Build()
    plant = actuated.cassie.plant
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    plant_context = plant.GetMyContextFromRoot(root)
    start = start or walkers.default_start(actor_spec)
    if start == "fixed_point":
        plant.SetPositions(plant_context,
                           walkers.standing_positions(plant, start, commands[0, 2]))
    elif start != "home":
        raise ValueError(f"Unknown start '{start}'. Valid starts are: "
                         f"{list(walkers.VALID_STARTS)}")
    monitor = FallMonitor(diagram, actuated.cassie)
    simulator.set_monitor(monitor)
    simulator.Initialize()
    return WalkingSimulation(simulator, diagram, actuated, monitor, schedule, visualizer)


def run_walking(actor_spec: str, times, commands, *, log_period: float = 0.01,
                push=None, meshcat=None, start: str | None = None,
                leg_contact: bool | None = None, time_step: float | None = None) -> WalkingRun:
    """Simulate Cassie under ``actor_spec`` following a zero-order-hold command schedule.

    ``times`` (K,) are the instants (s) at which ``commands`` (K x 4) take
    effect; the run lasts until ``times[-1]``. ``push`` = (force_W (3, N),
    start s, duration s) applies a pelvis push. ``start`` is "fixed_point"
    (the standing equilibrium at the first commanded height; the expert's
    default) or "home" (the model's home keyframe, where learned policies
    start their training rollouts; their default).
    """
    loop = build_walking_simulation(actor_spec, times, commands, push=push, meshcat=meshcat,
                                    start=start, leg_contact=leg_contact, time_step=time_step)
    if loop.visualizer is not None:
        loop.visualizer.StartRecording()
    run = log_walking(loop, actor_spec, float(np.asarray(times, dtype=float)[-1]), log_period)
    if loop.visualizer is not None:
        loop.visualizer.StopRecording()
        loop.visualizer.PublishRecording()
    return run


def log_walking(loop: WalkingSimulation, actor: str, duration: float,
                log_period: float = 0.01) -> WalkingRun:
    """Advance ``loop`` to ``duration`` (s), logging command and outputs every ``log_period``;
    a fall ends the run (its monitor, ``loop.monitor``, says when and why)."""
    simulator, monitor, schedule = loop.simulator, loop.monitor, loop.schedule
    cassie = loop.actuated.cassie
    outputs_context = cassie.outputs.GetMyContextFromRoot(simulator.get_mutable_context())
    measured_port, pose_port = cassie.measured_outputs, cassie.pose_world
    log_t, log_u, log_y, log_p = [], [], [], []
    start = time.perf_counter()
    try:
        for t in np.arange(log_period, duration + 1e-9, log_period):
            monitor.advance(simulator, t)
            log_t.append(t)
            log_u.append(schedule.value(t).ravel())
            log_y.append(measured_port.Eval(outputs_context).copy())
            log_p.append(pose_port.Eval(outputs_context).copy())
    except FallDetected:
        pass  # the run keeps what was simulated before the fall
    wall = time.perf_counter() - start
    return WalkingRun(actor, np.array(log_t), np.array(log_u).reshape(-1, 4),
                      np.array(log_y).reshape(-1, 4), np.array(log_p).reshape(-1, 3),
                      duration, monitor.fall_time, monitor.reason, wall)
