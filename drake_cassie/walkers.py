"""Walkers by name: one typed config, one spec-string parser, one builder.

A walker (ARCHITECTURE.md) is a Diagram with the contract ports

    command [vx_d m/s, vy_d m/s, z_d m, yaw_rate_d rad/s]
        -> walker
        -> measured_outputs [vx m/s, vy m/s, z m, yaw_rate rad/s]
        -> pose_world [x m, y m, yaw rad]        (world frame W)

Which walker is a :data:`WalkerConfig`, a small union of dataclasses:

* :class:`ExpertWalkerConfig`: Cassie under the model-based
  ``WalkingController`` (optional ``WalkingControllerConfig`` overrides);
* :class:`PolicyWalkerConfig`: Cassie under a learned ``WalkingPolicy``
  checkpoint;
* :class:`SurrogateWalkerConfig`: an identified model (``.json``) as a
  ``LinearSystem`` (with its fitted output offsets: an ``AffineSystem``)
  plus planar kinematics.

Spec strings (the CLI's ``--walker`` / ``--actor``) parse into it with
:func:`parse_walker_spec`:

    expert                      the expert, default config
    expert:{json}               the expert with overrides, e.g.
                                expert:{"sagittal_feedback_scale": 0.6}
    policy:<checkpoint>         e.g. policy:models/policies/mlp_walking
    surrogate:<model .json>     e.g. surrogate:models/identified/mlp_walking.json

:func:`MakeWalker` (a Diagram) and :func:`AddWalker` (into a builder) build
any of them. Both walker Diagrams have ``SetInitialConditions(context,
pose_world, command)``; the Cassie walkers also ``FallReason(root_context)``
(None while upright). Only experiments and the CLI import this module; the
layers below (navigation, surrogate, policy, control, robot) do not.
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path
from typing import Any, Callable, Union

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import Diagram, DiagramBuilder

from drake_cassie import names, paths
from drake_cassie.diagrams import ActorFactory, AddActuatedCassie, AddMeshcatVisualizer
from drake_cassie.robot.cassie_plant import CassieConfig
from drake_cassie.surrogate.walker import SurrogateWalker
from drake_cassie.sysid.model import IdentifiedMimoModel

VALID_WALKER_KINDS = ("expert", "policy", "surrogate")
VALID_WALKER_SPECS = ("expert", "expert:{json overrides}", "policy:<checkpoint>",
                      "surrogate:<identified model .json>")


class WalkerSpecError(ValueError):
    """A walker spec or config names an unknown kind, or a file that is missing or malformed."""


@dataclasses.dataclass
class ExpertWalkerConfig:
    """Cassie under the model-based walking expert.

    Attributes:
        overrides: ``WalkingControllerConfig`` fields to change (name -> value).
    """

    overrides: dict[str, Any] = dataclasses.field(default_factory=dict)
    kind = "expert"


@dataclasses.dataclass
class PolicyWalkerConfig:
    """Cassie under a learned ``WalkingPolicy``.

    Attributes:
        checkpoint: checkpoint ``<stem>`` (or ``<stem>.pt`` / ``<stem>.json``).
    """

    checkpoint: str = ""
    kind = "policy"


@dataclasses.dataclass
class SurrogateWalkerConfig:
    """The identified closed loop as a walker.

    Attributes:
        model: identified model JSON (``IdentifiedMimoModel.save_json``).
        measurement_noise_std: sensor noise std per output (m/s, m/s, m,
            rad/s), or None for noise-free measured_outputs.
        measurement_period: noise resampling period (s).
    """

    model: str = ""
    measurement_noise_std: list[float] | None = None
    measurement_period: float = 0.01
    kind = "surrogate"


WalkerConfig = Union[ExpertWalkerConfig, PolicyWalkerConfig, SurrogateWalkerConfig]


# ----- parsing -------------------------------------------------------------

def parse_walker_spec(spec: str | WalkerConfig, *, check: bool = True) -> WalkerConfig:
    """The :data:`WalkerConfig` of a spec string (see the module docstring).

    A config passes through (checked). With ``check`` the overrides, the
    checkpoint or the model file are read now, so a bad spec fails before
    anything is simulated.

    Raises:
        WalkerSpecError: unknown kind (the message lists the valid ones), a
            file that does not exist or does not parse, channels that do not
            match the walker outputs, or unknown expert overrides.
    """
    if isinstance(spec, (ExpertWalkerConfig, PolicyWalkerConfig, SurrogateWalkerConfig)):
        config = spec
    elif not isinstance(spec, str):
        raise WalkerSpecError(f"a walker spec must be a string or a WalkerConfig; received "
                              f"{type(spec).__name__}")
    else:
        kind, separator, argument = spec.partition(":")
        if kind == "expert":
            overrides = {}
            if argument:
                try:
                    overrides = json.loads(argument)
                except json.JSONDecodeError as error:
                    raise WalkerSpecError(f"walker spec '{spec}': the expert overrides are not "
                                          f"valid JSON ({error})") from error
                if not isinstance(overrides, dict):
                    raise WalkerSpecError(f"walker spec '{spec}': the expert overrides must be "
                                          "a JSON object of WalkingControllerConfig fields")
            config = ExpertWalkerConfig(overrides)
        elif kind == "policy" and argument:
            config = PolicyWalkerConfig(argument)
        elif kind == "surrogate" and argument:
            config = SurrogateWalkerConfig(argument)
        elif kind in ("policy", "surrogate"):
            raise WalkerSpecError(f"walker spec '{spec}' names no file. Valid specs are: "
                                  f"{list(VALID_WALKER_SPECS)}")
        else:
            raise WalkerSpecError(f"Unknown walker kind '{kind}' in spec '{spec}'. Valid kinds "
                                  f"are: {list(VALID_WALKER_KINDS)} (specs: "
                                  f"{list(VALID_WALKER_SPECS)})")
    if check:
        check_walker_config(config)
    return config


def walker_spec(config: WalkerConfig) -> str:
    """The spec string of a config (``parse_walker_spec(walker_spec(c)) == c``)."""
    if isinstance(config, ExpertWalkerConfig):
        return "expert" + (f":{json.dumps(config.overrides, sort_keys=True)}"
                           if config.overrides else "")
    if isinstance(config, PolicyWalkerConfig):
        return f"policy:{config.checkpoint}"
    if isinstance(config, SurrogateWalkerConfig):
        return f"surrogate:{config.model}"
    raise WalkerSpecError(f"not a WalkerConfig: {type(config).__name__}")


def check_walker_config(config: WalkerConfig) -> None:
    """Raise WalkerSpecError unless the config's overrides / files load."""
    if isinstance(config, ExpertWalkerConfig):
        from drake_cassie.control.walking import WalkingControllerConfig
        valid = [f.name for f in dataclasses.fields(WalkingControllerConfig)]
        unknown = sorted(set(config.overrides) - set(valid))
        if unknown:
            raise WalkerSpecError(f"expert overrides {unknown} are not WalkingControllerConfig "
                                  f"fields. Valid fields are: {valid}")
    elif isinstance(config, PolicyWalkerConfig):
        _load_policy_model(config)
    elif isinstance(config, SurrogateWalkerConfig):
        load_walker_model(config.model)
    else:
        raise WalkerSpecError(f"not a WalkerConfig: {type(config).__name__}")


def load_walker_model(path: str | os.PathLike) -> IdentifiedMimoModel:
    """An identified model whose channels are the walker's [vx, vy, z, yaw_rate].

    Raises:
        WalkerSpecError: missing file, malformed JSON, or other channels.
    """
    from drake_cassie.sysid.model import ModelFormatError
    path = Path(path)
    if not path.is_file():
        raise WalkerSpecError(f"identified model '{path}' does not exist")
    try:
        model = IdentifiedMimoModel.load_json(path)
    except (ModelFormatError, ValueError, TypeError, KeyError) as error:
        raise WalkerSpecError(f"identified model '{path}' does not parse: {error}") from error
    if tuple(model.output_names) != names.OUTPUT_CHANNELS or model.num_inputs != 4:
        raise WalkerSpecError(
            f"identified model '{path}': channels {list(model.output_names)} "
            f"({model.num_inputs} inputs) do not match the walker's outputs "
            f"{list(names.OUTPUT_CHANNELS)} (4 inputs)")
    return model


def _load_policy_model(config: PolicyWalkerConfig):
    from drake_cassie.policy.checkpoint import CheckpointError, load_policy
    try:
        return load_policy(config.checkpoint)
    except CheckpointError as error:
        raise WalkerSpecError(f"policy checkpoint '{config.checkpoint}': {error}") from error


# ----- facts of a walker ---------------------------------------------------

def walker_command_box(config: WalkerConfig) -> np.ndarray:
    """(4, 2) [low, high] per command channel that the walker accepts (m/s, m/s, m, rad/s).

    The expert's and the surrogate's: ``names.WALKING_COMMAND_BOX``; a
    policy's: its training box if its sidecar records one, else the same.
    """
    config = parse_walker_spec(config, check=False)
    if isinstance(config, PolicyWalkerConfig):
        from drake_cassie.policy.walking_policy import policy_command_box
        return policy_command_box(_load_policy_model(config).spec)
    return np.array(names.WALKING_COMMAND_BOX, dtype=float)


def walker_sha256(config: WalkerConfig | str) -> str:
    """A checksum of what the walker runs (for run records): the policy's weights file, the
    identified model file, or the expert's controller config with its overrides."""
    import hashlib
    config = parse_walker_spec(config, check=False)
    if isinstance(config, PolicyWalkerConfig):
        from drake_cassie.policy.checkpoint import checkpoint_stem
        stem = checkpoint_stem(config.checkpoint)
        data = stem.with_name(stem.name + ".pt").read_bytes()
    elif isinstance(config, SurrogateWalkerConfig):
        data = Path(config.model).read_bytes()
    else:
        from drake_cassie.control.walking import WalkingControllerConfig
        expert = dataclasses.asdict(WalkingControllerConfig(**config.overrides))
        data = json.dumps(expert, sort_keys=True, default=str).encode()
    return hashlib.sha256(data).hexdigest()


def walker_name(config: WalkerConfig) -> str:
    """A short file-name-safe label: "expert", the checkpoint stem, or the model stem."""
    config = parse_walker_spec(config, check=False)
    if isinstance(config, ExpertWalkerConfig):
        return "expert"
    if isinstance(config, PolicyWalkerConfig):
        from drake_cassie.policy.checkpoint import checkpoint_stem
        return checkpoint_stem(config.checkpoint).name
    return f"surrogate_{Path(config.model).stem}"


def identified_model_file(config: WalkerConfig) -> Path:
    """The identified model of a walker: its own for a surrogate, else
    ``models/identified/<expert | checkpoint stem>.json`` (``drake-cassie identify``'s)."""
    config = parse_walker_spec(config, check=False)
    if isinstance(config, SurrogateWalkerConfig):
        return Path(config.model)
    return paths.IDENTIFIED_MODELS_DIR / f"{walker_name(config)}.json"


def is_cassie_walker(config: WalkerConfig) -> bool:
    """True for the walkers that simulate the Cassie plant (expert, policy)."""
    return not isinstance(parse_walker_spec(config, check=False), SurrogateWalkerConfig)


def make_actor_factory(config: WalkerConfig | str) -> tuple[ActorFactory, CassieConfig]:
    """Actor factory ``make_actor(plant)`` of a Cassie walker and the plant config it acts through.

    The expert: ``WalkingController`` on ``walking_cassie_config()``; a
    policy: ``WalkingPolicy`` on the plant of its sidecar (time step, PD gains,
    leg-leg contact).
    """
    config = parse_walker_spec(config)
    if isinstance(config, ExpertWalkerConfig):
        from drake_cassie.control.walking import (WalkingController, WalkingControllerConfig,
                                                  walking_cassie_config)
        controller_config = WalkingControllerConfig(**config.overrides)
        return (lambda plant: WalkingController(plant, controller_config)), \
            walking_cassie_config()
    if isinstance(config, PolicyWalkerConfig):
        from drake_cassie.policy.walking_policy import policy_actor
        from drake_cassie.robot.cassie_plant import JointPdGains
        model = _load_policy_model(config)
        spec = model.spec
        gains = {joint: JointPdGains(*kp_kd) for joint, kp_kd in (spec.pd_gains or {}).items()}
        cassie_config = CassieConfig(pd_gains=gains) if gains else CassieConfig()
        if spec.plant_time_step:
            cassie_config.time_step = spec.plant_time_step
        cassie_config.leg_contact = spec.plant_leg_contact
        return policy_actor(model), cassie_config
    raise WalkerSpecError(f"'{walker_spec(config)}' is not a Cassie walker; it has no actor. "
                          f"Actors are: ['expert', 'policy:<checkpoint>']")


def default_start(config: WalkerConfig) -> str:
    """Where a Cassie walker starts: "home" (the keyframe a policy is trained from) or
    "fixed_point" (the standing equilibrium at the commanded height; the expert)."""
    return "home" if isinstance(parse_walker_spec(config, check=False),
                                PolicyWalkerConfig) else "fixed_point"


VALID_STARTS = ("fixed_point", "home")


def standing_positions(plant, start: str, height: float) -> np.ndarray:
    """Plant positions of a standing start at the origin, yaw 0: the home keyframe, or the
    standing fixed point at ``height`` (m, clipped to the walking box's heights)."""
    if start == "home":
        from drake_cassie.robot.cassie_plant import home_positions
        return np.asarray(home_positions(plant), dtype=float).copy()
    if start == "fixed_point":
        from drake_cassie.robot.fixed_point import SolveStandingFixedPoint
        low, high = names.WALKING_COMMAND_BOX[2]
        return SolveStandingFixedPoint(plant, float(np.clip(height, low, high))).positions
    raise ValueError(f"Unknown start '{start}'. Valid starts are: {list(VALID_STARTS)}")


# ----- builders ------------------------------------------------------------

class CassieWalkerDiagram(Diagram):
    """Cassie plant + actor as a walker Diagram (ports: see the module docstring).

    Also exports ``cassie_state`` (plant state, q then v).

    Args:
        cassie_config: the plant configuration.
        make_actor: ``make_actor(plant)`` -> the actor LeafSystem.
        start: "home" or "fixed_point" (see :func:`default_start`).
        meshcat: draw the illustration geometry there (optional).
    """

    def __init__(self, cassie_config: CassieConfig, make_actor: ActorFactory, *,
                 start: str = "home", actor_name: str = "actor",
                 meshcat: Meshcat | None = None):
        super().__init__()
        if start not in VALID_STARTS:
            raise ValueError(f"Unknown start '{start}'. Valid starts are: {list(VALID_STARTS)}")
        from drake_cassie.robot.fall_detection import FallMonitor
        builder = DiagramBuilder()
        actuated = AddActuatedCassie(builder, cassie_config, make_actor, actor_name=actor_name)
        builder.ExportInput(actuated.actor.GetInputPort("command"), "command")
        builder.ExportOutput(actuated.cassie.measured_outputs, "measured_outputs")
        builder.ExportOutput(actuated.cassie.pose_world, "pose_world")
        builder.ExportOutput(actuated.cassie.state_output, "cassie_state")
        self.visualizer = (AddMeshcatVisualizer(builder, actuated.cassie, meshcat)
                           if meshcat is not None else None)
        builder.BuildInto(self)
        self.set_name("cassie_walker")
        self.cassie = actuated.cassie
        self.actor = actuated.actor
        self.start = start
        self._fall_monitor = FallMonitor(self, actuated.cassie)
        self._standing: dict[float, np.ndarray] = {}

    @property
    def plant(self):
        return self.cassie.plant

    def SetInitialConditions(self, context, pose_world, command) -> None:
        """Stand still at ``pose_world`` [x, y, yaw] (m, m, rad).

        The pose is the start posture (see ``start``; the fixed point at
        ``command[2]`` m) moved to [x, y] and turned by yaw about world +z;
        velocities zero. Cassie cannot start already walking, so the
        command's speeds are ignored. ``context`` is this diagram's context.
        """
        plant = self.plant
        height = round(float(command[2]), 6)
        if height not in self._standing:
            self._standing[height] = standing_positions(plant, self.start, height)
        plant_context = self.GetMutableSubsystemContext(plant, context)
        plant.SetPositions(plant_context, self._standing[height])
        plant.SetVelocities(plant_context, np.zeros(plant.num_velocities()))
        pelvis = plant.GetBodyByName(names.PELVIS_BODY)
        X_WP = plant.EvalBodyPoseInWorld(plant_context, pelvis)
        x, y, yaw = (float(v) for v in pose_world)
        X_WW = RigidTransform(RotationMatrix.MakeZRotation(yaw), [x, y, 0.0])
        plant.SetFreeBodyPose(plant_context, pelvis, X_WW.multiply(X_WP))

    def FallReason(self, root_context) -> str | None:
        """Why Cassie is down (``FallMonitor.check``), or None while upright."""
        return self._fall_monitor.check(root_context)


def MakeWalker(config: WalkerConfig | str, *, leg_contact: bool | None = None,
               start: str | None = None, generator: np.random.Generator | None = None,
               meshcat: Meshcat | None = None) -> Diagram:
    """The walker Diagram of ``config`` (or a spec string).

    Args:
        leg_contact: override ``CassieConfig.leg_contact`` (Cassie walkers).
        start: override :func:`default_start` (Cassie walkers).
        generator: numpy Generator for a surrogate's sensor noise.
        meshcat: draw Cassie there (Cassie walkers).

    Returns a :class:`CassieWalkerDiagram` or a :class:`SurrogateWalker`.
    """
    config = parse_walker_spec(config)
    if isinstance(config, SurrogateWalkerConfig):
        return SurrogateWalker(load_walker_model(config.model),
                               measurement_noise_std=config.measurement_noise_std,
                               measurement_period=config.measurement_period,
                               generator=generator)
    make_actor, cassie_config = make_actor_factory(config)
    if leg_contact is not None:
        cassie_config.leg_contact = leg_contact
    return CassieWalkerDiagram(cassie_config, make_actor, start=start or default_start(config),
                               meshcat=meshcat)


def AddWalker(builder: DiagramBuilder, config: WalkerConfig | str, *, name: str = "walker",
              **kwargs) -> Diagram:
    """Add :func:`MakeWalker`'s Diagram to ``builder`` under ``name``; returns it."""
    return builder.AddNamedSystem(name, MakeWalker(config, **kwargs))


def MakeWalkerFactory(config: WalkerConfig | str, *, name: str = "walker",
                      **kwargs) -> Callable[[DiagramBuilder], Diagram]:
    """``factory(builder)`` adding the walker (``MakeNavigationDiagram``'s ``walker_factory``)."""
    config = parse_walker_spec(config)
    return lambda builder: AddWalker(builder, config, name=name, **kwargs)


# ----- closed loop beside its surrogate -------------------------------------

CLOSED_LOOP_NAME = "closed_loop"
SURROGATE_NAME = "surrogate"


def MakeSideBySideDiagram(closed_loop: WalkerConfig | str, surrogate: WalkerConfig | str | None
                          = None, *, command_source=None, log_period: float = 0.01,
                          leg_contact: bool | None = None) -> Diagram:
    """One command source feeding a Cassie walker and the surrogate identified from it.

    ::

        command_source --command--+--> closed_loop (Cassie + actor) --> closed_loop_outputs
                                  +--> surrogate (identified model)  --> surrogate_outputs

    Args:
        closed_loop: a Cassie walker (expert or policy).
        surrogate: the surrogate walker (default: ``surrogate:`` of the closed
            loop's identified model, :func:`identified_model_file`).
        command_source: a System with one 4-D output (added as
            "command_source"); None exports the shared input port ``command``.
        log_period: period (s) of the VectorLogSinks "<port>_logger" on
            ``command``, ``closed_loop_outputs`` and ``surrogate_outputs``.

    Exported: ``closed_loop_outputs``, ``closed_loop_pose_world``,
    ``surrogate_outputs``, ``surrogate_pose_world``, ``command``.
    """
    from pydrake.systems.primitives import LogVectorOutput, PassThrough
    closed_loop = parse_walker_spec(closed_loop)
    if not is_cassie_walker(closed_loop):
        raise WalkerSpecError(f"the closed loop must be a Cassie walker (expert or policy); "
                              f"received '{walker_spec(closed_loop)}'")
    surrogate = parse_walker_spec(surrogate if surrogate is not None else
                                  f"surrogate:{identified_model_file(closed_loop)}")
    if is_cassie_walker(surrogate):
        raise WalkerSpecError(f"the surrogate must be a surrogate walker; received "
                              f"'{walker_spec(surrogate)}'")
    builder = DiagramBuilder()
    cassie = AddWalker(builder, closed_loop, name=CLOSED_LOOP_NAME, leg_contact=leg_contact)
    model = AddWalker(builder, surrogate, name=SURROGATE_NAME)
    fan_out = builder.AddNamedSystem("command", PassThrough(4))
    if command_source is None:
        builder.ExportInput(fan_out.get_input_port(), "command")
    else:
        source = builder.AddNamedSystem("command_source", command_source)
        builder.Connect(source.get_output_port(), fan_out.get_input_port())
    for walker in (cassie, model):
        builder.Connect(fan_out.get_output_port(), walker.GetInputPort("command"))
    signals = {"command": fan_out.get_output_port(),
               "closed_loop_outputs": cassie.GetOutputPort("measured_outputs"),
               "closed_loop_pose_world": cassie.GetOutputPort("pose_world"),
               "surrogate_outputs": model.GetOutputPort("measured_outputs"),
               "surrogate_pose_world": model.GetOutputPort("pose_world")}
    for name, port in signals.items():
        if name != "command" or command_source is not None:
            builder.ExportOutput(port, name)
        if name in ("command", "closed_loop_outputs", "surrogate_outputs"):
            LogVectorOutput(port, builder, log_period).set_name(f"{name}_logger")
    diagram = builder.Build()
    diagram.set_name("closed_loop_beside_surrogate")
    return diagram


def SetSideBySideInitialConditions(diagram: Diagram, context, pose_world, command) -> None:
    """Both walkers at ``pose_world`` [x, y, yaw]: Cassie standing, the surrogate at rest
    under ``command`` (its steady state)."""
    for name in (CLOSED_LOOP_NAME, SURROGATE_NAME):
        walker = diagram.GetSubsystemByName(name)
        walker.SetInitialConditions(walker.GetMyMutableContextFromRoot(context), pose_world,
                                    command)
