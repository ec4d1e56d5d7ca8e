"""Builders of the project's Drake diagrams.

``MakeStandingDiagram(config) -> StandingDiagram``: Cassie plant, standing
controller, a constant pelvis-height command, optional Meshcat.
"""

from __future__ import annotations

import dataclasses

from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_cassie.control.standing import StandingController, StandingControllerConfig
from drake_cassie.robot.cassie_plant import AddCassie, CassieConfig, CassieHandles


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
    height_command: ConstantVectorSource
    visualizer: MeshcatVisualizer | None = None


def AddMeshcatVisualizer(builder: DiagramBuilder, cassie: CassieHandles,
                         meshcat: Meshcat) -> MeshcatVisualizer:
    """Illustration geometry of the scene to Meshcat."""
    return MeshcatVisualizer.AddToBuilder(
        builder, cassie.scene_graph, meshcat,
        MeshcatVisualizerParams(role=Role.kIllustration))


def MakeStandingDiagram(config: StandingDiagramConfig | None = None, *,
                        meshcat: Meshcat | None = None) -> StandingDiagram:
    """Cassie standing at ``config.pelvis_height`` under the standing controller."""
    config = config or StandingDiagramConfig()
    builder = DiagramBuilder()
    cassie = AddCassie(builder, config.cassie)
    controller = builder.AddNamedSystem(
        "standing_controller", StandingController(cassie.plant, config.controller))
    height = builder.AddNamedSystem(
        "pelvis_height_command", ConstantVectorSource([config.pelvis_height]))
    builder.Connect(height.get_output_port(), controller.GetInputPort("pelvis_height_command"))
    builder.Connect(cassie.state_output, controller.GetInputPort("cassie_state"))
    builder.Connect(controller.GetOutputPort("desired_motor_state"),
                    cassie.desired_motor_state_input)
    builder.Connect(controller.GetOutputPort("feedforward_torque"),
                    cassie.feedforward_torque_input)
    builder.ExportOutput(cassie.measured_outputs, "measured_outputs")
    builder.ExportOutput(cassie.pose_world, "pose_world")
    visualizer = AddMeshcatVisualizer(builder, cassie, meshcat) if meshcat else None
    diagram = builder.Build()
    diagram.set_name("cassie_standing")
    return StandingDiagram(diagram, cassie, controller, height, visualizer)
