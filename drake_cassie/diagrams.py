"""Builders of the project's Drake diagrams.

The walker contract (``../ARCHITECTURE``): a walker is a Diagram with an
input port ``command`` = [vx_d, vy_d, z_d, yaw_rate_d] (heading-frame m/s,
m/s, pelvis height m, rad/s) and output ports ``measured_outputs`` =
[vx, vy, z, yaw_rate] and ``pose_world`` = [x, y, yaw] (m, m, rad).

An *actor* is any LeafSystem that drives Cassie through the learned
policy's interface: input ports ``command`` (4) and ``cassie_state`` (plant
state), output port ``motor_position_targets`` (10 rad, MOTOR_JOINTS
order) sent to the plant's joint PD with zero desired velocity.

* ``AddActuatedCassie(builder, cassie_config, make_actor)`` adds the plant
  and an actor and wires them; returns the handles.
* ``MakeCassieWalker(cassie_config, make_actor)`` returns a walker Diagram.
* ``MakeHeldPostureDiagram(cassie_config, height)``: the bare plant holding
  a standing fixed point (benchmark reference).
* ``MakeStandingDiagram(config)`` returns Cassie under the standing
  controller with a constant command.
"""


import dataclasses
from typing import Callable

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, Multiplexer

from drake_cassie.control.standing import StandingController, StandingControllerConfig
from drake_cassie.robot.cassie_plant import AddCassie, CassieConfig, CassieHandles

ActorFactory = Callable[[MultibodyPlant], LeafSystem]


@dataclasses.dataclass
class ActuatedCassie:
    cassie: CassieHandles
    actor: LeafSystem


def AddMotorTargetsToCassie(builder: DiagramBuilder, cassie: CassieHandles,
                            motor_position_targets) -> None:
    """Route a 10-D motor-position-target port to the joint PD (zero v_d, no feed-forward)."""
    n = cassie.plant.num_actuators()
    mux = builder.AddNamedSystem("desired_motor_state_mux", Multiplexer([n, n]))
    zeros = builder.AddNamedSystem("zero_motor_velocity", ConstantVectorSource(np.zeros(n)))
    no_torque = builder.AddNamedSystem("zero_feedforward_torque",
                                       ConstantVectorSource(np.zeros(n)))
    builder.Connect(motor_position_targets, mux.get_input_port(0))
    builder.Connect(zeros.get_output_port(), mux.get_input_port(1))
    builder.Connect(mux.get_output_port(), cassie.desired_motor_state_input)
    builder.Connect(no_torque.get_output_port(), cassie.feedforward_torque_input)


def AddActuatedCassie(builder: DiagramBuilder, cassie_config: CassieConfig | None,
                      make_actor: ActorFactory, *, actor_name: str = "actor") -> ActuatedCassie:
    """Cassie plant plus the actor ``make_actor(plant)``, wired state -> actor -> PD."""
    cassie = AddCassie(builder, cassie_config)
    actor = builder.AddNamedSystem(actor_name, make_actor(cassie.plant))
    builder.Connect(cassie.state_output, actor.GetInputPort("cassie_state"))
    AddMotorTargetsToCassie(builder, cassie, actor.GetOutputPort("motor_position_targets"))
    return ActuatedCassie(cassie, actor)


def AddMeshcatVisualizer(builder: DiagramBuilder, cassie: CassieHandles,
                         meshcat: Meshcat) -> MeshcatVisualizer:
    """Illustration geometry of the scene to Meshcat."""
    return MeshcatVisualizer.AddToBuilder(
        builder, cassie.scene_graph, meshcat,
        MeshcatVisualizerParams(role=Role.kIllustration))


def _export_walker_ports(builder: DiagramBuilder, actuated: ActuatedCassie) -> None:
    builder.ExportOutput(actuated.cassie.measured_outputs, "measured_outputs")
    builder.ExportOutput(actuated.cassie.pose_world, "pose_world")
    builder.ExportOutput(actuated.cassie.state_output, "cassie_state")


@dataclasses.dataclass
class CassieWalker:
    diagram: Diagram
    cassie: CassieHandles
    actor: LeafSystem
    visualizer: MeshcatVisualizer | None = None


def MakeCassieWalker(cassie_config: CassieConfig | None, make_actor: ActorFactory, *,
                     name: str = "cassie_walker", actor_name: str = "actor",
                     meshcat: Meshcat | None = None) -> CassieWalker:
    """A walker Diagram: exported ``command`` in; ``measured_outputs``, ``pose_world`` out."""
    builder = DiagramBuilder()
    actuated = AddActuatedCassie(builder, cassie_config, make_actor, actor_name=actor_name)
    builder.ExportInput(actuated.actor.GetInputPort("command"), "command")
    _export_walker_ports(builder, actuated)
    visualizer = AddMeshcatVisualizer(builder, actuated.cassie, meshcat) if meshcat else None
    diagram = builder.Build()
    diagram.set_name(name)
    return CassieWalker(diagram, actuated.cassie, actuated.actor, visualizer)


@dataclasses.dataclass
class HeldPostureDiagram:
    diagram: Diagram
    cassie: CassieHandles
    positions: np.ndarray  # the fixed point's plant positions, to start from


def MakeHeldPostureDiagram(cassie_config: CassieConfig | None,
                           pelvis_height: float) -> HeldPostureDiagram:
    """The bare plant: joint PD holding the standing fixed point at ``pelvis_height`` (m).

    Constant motor targets and feed-forward torques, no controller system:
    the reference for the cost of a plant step.
    """
    from drake_cassie.robot.fixed_point import SolveStandingFixedPoint
    builder = DiagramBuilder()
    cassie = AddCassie(builder, cassie_config)
    fixed_point = SolveStandingFixedPoint(cassie.plant, pelvis_height)
    n = cassie.plant.num_actuators()
    targets = builder.AddNamedSystem("fixed_point_targets", ConstantVectorSource(
        np.concatenate([fixed_point.motor_positions(cassie.plant), np.zeros(n)])))
    torques = builder.AddNamedSystem("fixed_point_torques",
                                     ConstantVectorSource(fixed_point.motor_torques))
    builder.Connect(targets.get_output_port(), cassie.desired_motor_state_input)
    builder.Connect(torques.get_output_port(), cassie.feedforward_torque_input)
    diagram = builder.Build()
    diagram.set_name("cassie_held_posture")
    return HeldPostureDiagram(diagram, cassie, fixed_point.positions)


@dataclasses.dataclass
class StandingDiagramConfig:
    """Config of the standing diagram: plant, controller, and the height (m)."""

    cassie: CassieConfig = dataclasses.field(default_factory=CassieConfig)
    controller: StandingControllerConfig = dataclasses.field(
        default_factory=StandingControllerConfig)
    pelvis_height: float = 0.9


@dataclasses.dataclass
class StandingDiagram:
    diagram: Diagram
    cassie: CassieHandles
    controller: StandingController
    command: ConstantVectorSource
    visualizer: MeshcatVisualizer | None = None


def MakeStandingDiagram(config: StandingDiagramConfig | None = None, *,
                        meshcat: Meshcat | None = None) -> StandingDiagram:
    """Cassie standing at ``config.pelvis_height`` under the standing controller."""
    config = config or StandingDiagramConfig()
    builder = DiagramBuilder()
    actuated = AddActuatedCassie(
        builder, config.cassie, lambda plant: StandingController(plant, config.controller),
        actor_name="standing_controller")
    command = builder.AddNamedSystem(
        "command", ConstantVectorSource([0.0, 0.0, config.pelvis_height, 0.0]))
    builder.Connect(command.get_output_port(), actuated.actor.GetInputPort("command"))
    _export_walker_ports(builder, actuated)
    visualizer = AddMeshcatVisualizer(builder, actuated.cassie, meshcat) if meshcat else None
    diagram = builder.Build()
    diagram.set_name("cassie_standing")
    return StandingDiagram(diagram, actuated.cassie, actuated.actor, command, visualizer)
