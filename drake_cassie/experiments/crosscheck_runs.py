"""One command sequence in each simulator: the same actor on MuJoCo's and on Drake's Cassie.

Drake: the project's own closed loop (:func:`~drake_cassie.experiments.
walking_runs.build_walking_simulation`, as ``run_walking`` runs it: same
start, fall monitor, 0.01 s log), with a monitor that also counts leg-leg
contacts in the plant's contact results after every plant step.

MuJoCo: Agility's model (:class:`~drake_cassie.crosscheck.mujoco_cassie.
MujocoCassie`), started from the Drake run's own initial state. The actor
is the project's actor system itself (``WalkingPolicy`` for
``policy:<checkpoint>``, ``WalkingController`` for ``expert``), alone in a
Drake diagram that a Drake ``Simulator`` advances tick by tick
(:class:`ActorTicker`): initialisation and periodic discrete updates happen
as in the closed loop, with the ``cassie_state`` input fixed to the mapped
MuJoCo state and ``command`` to the schedule's value at the tick. The
timing is the closed loop's: a discrete system ticking at t_k = k T sees
the plant state *after* the plant's own step at t_k (the state after
k T / h + 1 steps), and its new targets drive the steps after that one.
Every MuJoCo step applies joint-side PD with the gains the actor uses on
the Drake plant and the Drake actuators' effort limits,
tau = clip(kp (q_d - q) - kd qdot, +-limit), through MuJoCo's motors
(ctrl = tau / gear).

Both logs are ``WalkingRun`` s, so the tracking figures are
:func:`~drake_cassie.experiments.evaluate_walking.settled_windows` (1 s
averages of the measured outputs after 1 s of settling following each
command change) and falls are :mod:`~drake_cassie.robot.fall_detection`'s
criteria, checked every 0.01 s in both. Leg-leg contacts are counted as
events: a contact pair (one geometry on a left-leg body, one on a
right-leg body) counts once from the step it appears until it separates;
steps with any leg-leg contact are counted too.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_cassie import names
from drake_cassie.control.walking import COMMAND_BOX
from drake_cassie.crosscheck.mujoco_cassie import (CrosscheckError, MujocoCassie, body_side,
                                                   load_mjcf, motor_effort_limits)
from drake_cassie.experiments.evaluate_walking import random_command_schedule, settled_windows
from drake_cassie.experiments.walking_runs import (WalkingRun, build_walking_simulation,
                                                   log_walking, make_actor_factory)
from drake_cassie.policy.checkpoint import check_plant_time_step, plant_pd_gains
from drake_cassie.records import write_json_atomic
from drake_cassie.robot.fall_detection import FallCriteria

COMMAND_HOLD = 4.0  # s each command is held
LOG_PERIOD = 0.01  # s, run_walking's
RECORD_FORMAT = ("drake_cassie.crosscheck", 1)
LEG_CONTACT_COUNTING = ("events: a contact pair (left-leg geometry, right-leg geometry) counts "
                        "once while it stays in contact; steps: simulator steps with any "
                        "leg-leg contact")


def command_sequence(seed: int, index: int, duration: float) -> tuple[np.ndarray, np.ndarray]:
    """Change times (K+1, s) and commands (K+1 x 4): uniform over the walking command box
    (``control.walking.COMMAND_BOX``), each held COMMAND_HOLD s, rng seeded [seed, index]."""
    rng = np.random.default_rng([seed, index])
    return random_command_schedule(rng, duration, box=COMMAND_BOX,
                                   hold=(COMMAND_HOLD, COMMAND_HOLD))


class ContactEvents:
    """Counts contact events (a pair once while it stays in contact) and steps with contact."""

    def __init__(self):
        self.active: set = set()
        self.events = 0
        self.steps = 0

    def update(self, pairs: set) -> None:
        self.events += len(pairs - self.active)
        self.steps += bool(pairs)
        self.active = pairs


class DrakeLegContacts:
    """Leg-leg contact pairs in a Drake Cassie plant's contact results.

    A pair is a point pair (or hydroelastic surface) between a geometry of
    a ``left_*`` body and one of a ``right_*`` body; with no such geometry
    pairs in the model, there are none.
    """

    def __init__(self, plant, model_instance):
        self._side = {}
        for body_index in plant.GetBodyIndices(model_instance):
            body = plant.get_body(body_index)
            side = body_side(body.name())
            if side is not None:
                for geometry in plant.GetCollisionGeometriesForBody(body):
                    self._side[geometry] = side

    def pairs(self, contact_results) -> set:
        found = set()
        ids = [(contact_results.point_pair_contact_info(i).point_pair().id_A,
                contact_results.point_pair_contact_info(i).point_pair().id_B)
               for i in range(contact_results.num_point_pair_contacts())]
        ids += [(contact_results.hydroelastic_contact_info(i).contact_surface().id_M(),
                 contact_results.hydroelastic_contact_info(i).contact_surface().id_N())
                for i in range(contact_results.num_hydroelastic_contacts())]
        for a, b in ids:
            side_a, side_b = self._side.get(a), self._side.get(b)
            if side_a and side_b and side_a != side_b:
                found.add(tuple(sorted((a.get_value(), b.get_value()))))
        return found


class _DrakeMonitor:
    """Simulator monitor: leg-leg contacts after every plant step, then the fall monitor."""

    def __init__(self, fall_monitor, cassie):
        self._fall_monitor = fall_monitor
        self._plant = cassie.plant
        self._legs = DrakeLegContacts(cassie.plant, cassie.model_instance)
        self.contacts = ContactEvents()

    def __call__(self, root_context):
        context = self._plant.GetMyContextFromRoot(root_context)
        results = self._plant.get_contact_results_output_port().Eval(context)
        self.contacts.update(self._legs.pairs(results))
        return self._fall_monitor(root_context)


@dataclasses.dataclass
class SequenceFigures:
    """One sequence in one simulator.

    Attributes:
      simulator: "mujoco" or "drake".
      simulated: s simulated (to the fall, or the whole sequence).
      fell_at, fall_reason: fall time (s) and cause, None if it did not fall.
      commanded, measured: M x 4 settled 1 s averages (command, measured outputs).
      leg_contact_events, leg_contact_steps: see LEG_CONTACT_COUNTING.
      pelvis_height_mean: m, mean logged pelvis height; pelvis_height_samples: how many.
      rod_stretch_max: m, per rod the largest |length - nominal| (MuJoCo; None in Drake,
        whose rods are distance constraints).
      loop_closure_at_start: m, rod-loop error of the mapped start state (MuJoCo).
      wall_time: s.
    """

    simulator: str
    simulated: float
    fell_at: float | None
    fall_reason: str | None
    commanded: np.ndarray
    measured: np.ndarray
    leg_contact_events: int
    leg_contact_steps: int
    pelvis_height_mean: float
    pelvis_height_samples: int
    rod_stretch_max: dict[str, float] | None
    loop_closure_at_start: float | None
    wall_time: float

    @property
    def errors(self) -> np.ndarray:
        return self.measured - self.commanded

    @property
    def rmse(self) -> np.ndarray:
        errors = self.errors
        return np.sqrt(np.mean(errors ** 2, axis=0)) if len(errors) else np.full(4, np.nan)

    @property
    def real_time_factor(self) -> float:
        return self.simulated / self.wall_time if self.wall_time > 0 else float("nan")

    def to_dict(self) -> dict:
        data = dataclasses.asdict(self)
        data["commanded"] = self.commanded.tolist()
        data["measured"] = self.measured.tolist()
        data["rmse"] = dict(zip(names.OUTPUT_CHANNELS, [None if np.isnan(v) else float(v)
                                                        for v in self.rmse]))
        data["real_time_factor"] = self.real_time_factor
        return data

    @classmethod
    def from_dict(cls, data: dict) -> "SequenceFigures":
        fields = {f.name for f in dataclasses.fields(cls)}
        values = {k: v for k, v in data.items() if k in fields}
        values["commanded"] = np.asarray(values["commanded"], dtype=float).reshape(-1, 4)
        values["measured"] = np.asarray(values["measured"], dtype=float).reshape(-1, 4)
        return cls(**values)


def _figures(simulator: str, run: WalkingRun, times, contacts: ContactEvents,
             rod_stretch_max=None, loop_closure=None) -> SequenceFigures:
    commanded, measured = settled_windows(run, times)
    heights = run.measured_outputs[:, 2]
    simulated = run.fell_at if run.fell_at is not None else run.duration
    return SequenceFigures(simulator, float(simulated), run.fell_at, run.fall_reason, commanded,
                           measured, contacts.events, contacts.steps,
                           float(heights.mean()) if len(heights) else float("nan"),
                           int(len(heights)), rod_stretch_max, loop_closure, run.wall_time)


# ------------------------------------------------------------------------ Drake


def run_drake(loop, times, log_period: float = LOG_PERIOD) -> tuple[WalkingRun, ContactEvents]:
    """Advance a closed loop of ``build_walking_simulation`` as ``run_walking`` does, counting
    leg-leg contacts after every plant step."""
    cassie = loop.actuated.cassie
    monitor = _DrakeMonitor(loop.monitor, cassie)
    loop.simulator.set_monitor(monitor)
    run = log_walking(loop, loop.actuated.actor.get_name(),
                      float(np.asarray(times, dtype=float)[-1]), log_period)
    return run, monitor.contacts


# ----------------------------------------------------------------------- MuJoCo


class ActorTicker:
    """The project's actor system, alone in a Drake diagram, advanced tick by tick.

    ::

        command (fixed) -------+
        cassie_state (fixed) --+--> actor --> motor_position_targets (10, rad)

    ``initialize(x0, command0)`` runs the actor's initialisation events
    (``Simulator.Initialize``); ``tick(t_k, x, command)`` fixes the inputs
    and advances the simulator just past t_k, so the periodic discrete
    update at t_k reads them -- as in the closed loop, where the update at
    t_k reads the plant's state output after the plant's step at t_k.
    """

    def __init__(self, make_actor, plant, time_step: float):
        builder = DiagramBuilder()
        self.actor = builder.AddNamedSystem("actor", make_actor(plant))
        self.diagram = builder.Build()
        attribute = self.actor.GetUniquePeriodicDiscreteUpdateAttribute()
        if attribute is None or attribute.offset_sec() != 0.0:
            raise ValueError(f"actor {type(self.actor).__name__}: expected one periodic discrete "
                             f"update with offset 0 (its tick)")
        self.period = float(attribute.period_sec())
        check_plant_time_step(self.period, time_step)
        self.steps_per_tick = int(round(self.period / time_step))
        self._time_step = time_step
        self._state_port = self.actor.GetInputPort("cassie_state")
        self._command_port = self.actor.GetInputPort("command")
        self._targets_port = self.actor.GetOutputPort("motor_position_targets")
        for port in (self._state_port, self._command_port):
            if self.actor.HasDirectFeedthrough(port.get_index(), self._targets_port.get_index()):
                raise ValueError(f"actor {type(self.actor).__name__}: its targets depend directly "
                                 f"on '{port.get_name()}'; the cross-check ticks it at its period")
        self.simulator = Simulator(self.diagram)
        self.context = self.actor.GetMyContextFromRoot(self.simulator.get_mutable_context())

    def _fix(self, x, command) -> None:
        self._state_port.FixValue(self.context, np.asarray(x, dtype=float))
        self._command_port.FixValue(self.context, np.asarray(command, dtype=float))

    def initialize(self, x0, command0) -> np.ndarray:
        self._fix(x0, command0)
        self.simulator.Initialize()
        return self._targets_port.Eval(self.context).copy()

    def tick(self, t: float, x, command) -> np.ndarray:
        self._fix(x, command)
        self.simulator.AdvanceTo(t + 0.5 * self._time_step)
        return self._targets_port.Eval(self.context).copy()


def run_mujoco(cassie: MujocoCassie, ticker: ActorTicker, handles, x0, schedule, times, *,
               log_period: float = LOG_PERIOD, criteria: FallCriteria | None = None
               ) -> tuple[WalkingRun, ContactEvents, dict[str, float], float]:
    """Simulate Agility's Cassie under the ticked actor from Drake state ``x0``.

    ``handles`` are the Drake plant's CassieHandles (PD gains, effort limits,
    the measured-outputs system); ``schedule`` the closed loop's command
    PiecewisePolynomial. Returns the log, the leg-leg contacts, the max
    |rod stretch| per rod (m) and the start's loop-closure error (m).
    """
    criteria = criteria or FallCriteria()
    plant, outputs = handles.plant, handles.outputs
    h = cassie.time_step
    duration = float(np.asarray(times, dtype=float)[-1])
    n_steps = int(round(duration / h))
    log_every = int(round(log_period / h))
    check_every = max(1, int(round(criteria.check_period / h)))
    gains = plant_pd_gains(plant)
    kp = np.array([gains[j][0] for j in names.MOTOR_JOINTS])
    kd = np.array([gains[j][1] for j in names.MOTOR_JOINTS])
    limits = motor_effort_limits(plant)
    outputs_context = outputs.CreateDefaultContext()
    state_port = outputs.get_input_port()
    measured_port = outputs.GetOutputPort("measured_outputs")
    pose_port = outputs.GetOutputPort("pose_world")
    loop_closure = cassie.reset(x0)
    targets = ticker.initialize(cassie.drake_state(), schedule.value(0.0).ravel())
    contacts = ContactEvents()
    stretch = np.zeros(len(cassie.rods))
    log_t, log_u, log_y, log_p = [], [], [], []
    fell_at = fall_reason = None
    start = time.perf_counter()
    for n in range(n_steps + 1):
        cassie.step1()  # kinematics and contacts of the state after n steps
        t = n * h
        if n >= 1 and (n - 1) % ticker.steps_per_tick == 0:
            tick_time = (n - 1) * h
            targets = ticker.tick(tick_time, cassie.drake_state(),
                                  schedule.value(tick_time).ravel())
        contacts.update(cassie.leg_contact_pairs())
        np.maximum(stretch, np.abs(cassie.rod_stretch()), out=stretch)
        if n % check_every == 0:
            fall_reason = cassie.fall_reason(criteria)
            if fall_reason is not None:
                fell_at = t
                break
        if n > 0 and n % log_every == 0:
            state_port.FixValue(outputs_context, cassie.drake_state())
            log_t.append(t)
            log_u.append(schedule.value(t).ravel())
            log_y.append(measured_port.Eval(outputs_context).copy())
            log_p.append(pose_port.Eval(outputs_context).copy())
        if n == n_steps:
            break
        cassie.apply_joint_torques(cassie.joint_pd_torques(targets, kp, kd, limits))
        cassie.step2()
    wall = time.perf_counter() - start
    run = WalkingRun("mujoco", np.array(log_t), np.array(log_u).reshape(-1, 4),
                     np.array(log_y).reshape(-1, 4), np.array(log_p).reshape(-1, 3), duration,
                     fell_at, fall_reason, wall)
    return run, contacts, {r.name: float(s) for r, s in zip(cassie.rods, stretch)}, loop_closure


# -------------------------------------------------------------------- sequences


@dataclasses.dataclass
class SequenceJob:
    """One sequence to run (picklable, for worker processes)."""

    actor: str
    mjcf: str
    index: int
    seed: int
    duration: float
    leg_contact: bool
    drake: bool
    record_path: str | None = None

    def settings(self) -> dict:
        """What a stored record must match to be reused."""
        times, commands = command_sequence(self.seed, self.index, self.duration)
        return {"actor": self.actor, "actor_sha256": actor_sha256(self.actor),
                "mjcf_sha256": file_sha256(self.mjcf), "seed": self.seed,
                "index": self.index, "duration": self.duration,
                "command_hold": COMMAND_HOLD, "leg_contact": self.leg_contact,
                "times": times.tolist(), "commands": commands.tolist()}


def file_sha256(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def actor_sha256(actor: str) -> str | None:
    """sha256 of a policy actor's weights file (a record of another checkpoint is not reused)."""
    kind, _, argument = actor.partition(":")
    if kind != "policy":
        return None
    path = Path(argument)
    path = path if path.suffix == ".pt" else path.with_name(path.name + ".pt")
    return file_sha256(path) if path.is_file() else None


def load_record(path: Path, settings: dict) -> dict | None:
    """A stored sequence record, None if there is none; CrosscheckError if it is another run's."""
    if not path.is_file():
        return None
    record = json.loads(path.read_text())
    stored = record.get("settings", {})
    differing = [k for k in settings if stored.get(k) != settings[k]]
    if differing:
        raise CrosscheckError(f"{path} holds a sequence run with other settings ({differing}); "
                              f"remove it or use another --results")
    return record


def stored_record(job: SequenceJob) -> dict | None:
    """The job's stored record if it holds every part the job asks for, else None."""
    if not job.record_path:
        return None
    record = load_record(Path(job.record_path), job.settings()) or {}
    needed = ["mujoco"] + (["drake"] if job.drake else [])
    return record if all(record.get(part) for part in needed) else None


def run_sequence(job: SequenceJob) -> dict:
    """Run (or take from its stored record) one sequence in MuJoCo and, with ``job.drake``, in
    Drake; returns the record ``{"settings", "mujoco", "drake"}`` (figures as dicts), written
    atomically to ``job.record_path`` as it ends."""
    settings = job.settings()
    path = Path(job.record_path) if job.record_path else None
    record = (load_record(path, settings) if path else None) or {}
    needed = ["mujoco"] + (["drake"] if job.drake else [])
    if all(record.get(part) for part in needed):
        return record
    times = np.asarray(settings["times"])
    commands = np.asarray(settings["commands"])
    # The Drake closed loop, at its start: the start state both simulators share.
    loop = build_walking_simulation(job.actor, times, commands, leg_contact=job.leg_contact)
    handles = loop.actuated.cassie
    plant = handles.plant
    x0 = plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(
        loop.simulator.get_context())).copy()
    if not record.get("mujoco"):
        model = load_mjcf(job.mjcf, leg_contact=job.leg_contact,
                          time_step=plant.time_step())
        cassie = MujocoCassie(model, plant, source=job.mjcf)
        make_actor, _ = make_actor_factory(job.actor)
        ticker = ActorTicker(make_actor, plant, cassie.time_step)
        run, contacts, stretch, closure = run_mujoco(cassie, ticker, handles, x0, loop.schedule,
                                                     times)
        record["mujoco"] = _figures("mujoco", run, times, contacts, stretch, closure).to_dict()
    if job.drake and not record.get("drake"):
        run, contacts = run_drake(loop, times)
        record["drake"] = _figures("drake", run, times, contacts).to_dict()
    record["settings"] = settings
    record["format"] = list(RECORD_FORMAT)
    record["leg_contact_counting"] = LEG_CONTACT_COUNTING
    if path:
        write_json_atomic(path, record)
    return record
