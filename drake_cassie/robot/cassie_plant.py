"""Cassie as a Drake MultibodyPlant: ``AddCassie(builder, config) -> CassieHandles``.

What the plant holds, beyond the URDF (``models/cassie/cassie.urdf``):

* knee (shin) and heel springs as ``RevoluteSpring`` force elements
  (1500 and 1250 N*m/rad by default);
* achilles- and plantar-rod loop closures as rigid distance constraints
  (SAP discrete solver);
* joint-level PD on the ten motors (``PdControllerGains`` on the
  actuators: implicit in SAP, saturated at the joint-side effort limit);
* a ground half-space at z = 0 with Coulomb friction;
* optional leg-leg contact (``CassieConfig.leg_contact``): the shin, tarsus
  and foot capsules of one leg collide with the other leg's (nothing else
  of the robot collides with itself).

Ports of the returned handles::

    desired_motor_state (20: q_d [rad] then v_d [rad/s], MOTOR_JOINTS order)
    feedforward_torque  (10: joint-side N*m, ACTUATORS order)
                 |
            [ MultibodyPlant ] --> state (plant state, q then v)
                 |
            [ CassieOutputs ]  --> measured_outputs [vx, vy, z, yaw_rate]
"""


import dataclasses

import numpy as np
from pydrake.geometry import (Box, CollisionFilterDeclaration, GeometrySet,
                              ProximityProperties, AddContactMaterial, SceneGraph)
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (AddMultibodyPlant, CoulombFriction,
                                     MultibodyPlant, MultibodyPlantConfig)
from pydrake.multibody.tree import (ModelInstanceIndex, PdControllerGains,
                                    RevoluteSpring)
from pydrake.systems.framework import DiagramBuilder

from drake_cassie import names
from drake_cassie.paths import CASSIE_MODEL_FILE
from drake_cassie.robot import cassie_description as facts
from drake_cassie.robot.outputs import CassieOutputs
from drake_cassie.robot.write_model import loop_closures

# m, side of the square ground slab (top face at z = 0): 10 km either way,
# so 500 s identification runs never walk off its edge (a 200 m slab did).
GROUND_SIZE = 20000.0


@dataclasses.dataclass
class JointPdGains:
    """Joint-side PD gains of one motor: kp in N*m/rad, kd in N*m*s/rad."""

    kp: float = 0.0
    kd: float = 0.0


def _default_pd_gains() -> dict[str, JointPdGains]:
    # Stiff posture gains (2x the walking prototype's, which were found to
    # hold a stance), keyed by leg motor joint; both legs share them.
    return {
        "hip_roll": JointPdGains(1000.0, 40.0),
        "hip_yaw": JointPdGains(1000.0, 40.0),
        "hip_pitch": JointPdGains(880.0, 32.0),
        "knee": JointPdGains(960.0, 38.4),
        "foot": JointPdGains(500.0, 20.0),
    }


@dataclasses.dataclass
class CassieConfig:
    """Typed configuration of the Cassie plant (loadable from YAML).

    Attributes:
      time_step: plant period (s); 0.5 ms (2 kHz) is standard for Cassie.
      ground_friction: Coulomb friction coefficient of the ground (-).
      knee_spring_stiffness: shin-joint spring (N*m/rad).
      heel_spring_stiffness: heel-spring joint spring (N*m/rad).
      penetration_allowance: sets the default point-contact stiffness (m).
      sap_near_rigid_threshold: SAP's near-rigid regularisation threshold
        (Drake's default is 1); 0 turns it off, which keeps the standing
        plant laterally stable at a 1 ms step (with 1 it diverged after
        ~5.7 s at 1 ms, while 0.5 ms was stable either way).
      leg_contact: the shin, tarsus and foot capsules of one leg collide
        with the other leg's (Agility's model does; the real legs do).
        Off by default until the shipped walkers respect it: on this plant
        the expert and the shipped policies strike their own legs and fall
        (``benchmarks/benchmark_leg_contact.py``); off filters all of the
        robot's self-collision out.
      pd_gains: PD gains per leg motor joint ("hip_roll", ..., "foot"), or
        per full joint name ("left_knee") to set one side only.
    """

    time_step: float = 0.0005
    ground_friction: float = 1.0
    knee_spring_stiffness: float = facts.KNEE_SPRING_STIFFNESS
    heel_spring_stiffness: float = facts.HEEL_SPRING_STIFFNESS
    penetration_allowance: float = 0.001
    sap_near_rigid_threshold: float = 0.0
    leg_contact: bool = False
    pd_gains: dict[str, JointPdGains] = dataclasses.field(default_factory=_default_pd_gains)

    def validate(self) -> None:
        if not (self.time_step > 0 and np.isfinite(self.time_step)):
            raise ValueError(
                f"CassieConfig.time_step must be a positive number of seconds "
                f"(Cassie's plant is discrete); got {self.time_step}")
        if self.ground_friction <= 0:
            raise ValueError(f"ground_friction must be positive; got {self.ground_friction}")
        for field in ("knee_spring_stiffness", "heel_spring_stiffness"):
            if getattr(self, field) < 0:
                raise ValueError(f"{field} must be >= 0; got {getattr(self, field)}")
        valid = set(names.LEG_MOTOR_JOINTS) | set(names.MOTOR_JOINTS)
        for joint in self.pd_gains:
            if joint not in valid:
                raise ValueError(
                    f"Unknown joint name '{joint}' in pd_gains. Valid names are: "
                    f"{sorted(names.LEG_MOTOR_JOINTS)} or {list(names.MOTOR_JOINTS)}")

    def gains_for(self, joint_name: str) -> JointPdGains:
        """PD gains of a full motor joint name (per-joint entry overrides per-part)."""
        if joint_name in self.pd_gains:
            return self.pd_gains[joint_name]
        part = joint_name.split("_", 1)[1]
        return self.pd_gains.get(part, _default_pd_gains()[part])


@dataclasses.dataclass
class CassieHandles:
    """What AddCassie added: systems, the model instance, and named ports."""

    plant: MultibodyPlant
    scene_graph: SceneGraph
    model_instance: ModelInstanceIndex
    outputs: CassieOutputs
    config: CassieConfig

    @property
    def desired_motor_state_input(self):
        """20-D input: desired motor positions (rad) then velocities (rad/s)."""
        return self.plant.get_desired_state_input_port(self.model_instance)

    @property
    def feedforward_torque_input(self):
        """10-D input: joint-side feedforward motor torques (N*m), added to the PD."""
        return self.plant.get_actuation_input_port(self.model_instance)

    @property
    def state_output(self):
        return self.plant.get_state_output_port(self.model_instance)

    @property
    def measured_outputs(self):
        """[vx, vy] heading-frame pelvis velocity (m/s), z pelvis height (m), yaw rate (rad/s)."""
        return self.outputs.GetOutputPort("measured_outputs")

    @property
    def pose_world(self):
        """[x, y] pelvis position in the world (m), yaw (rad)."""
        return self.outputs.GetOutputPort("pose_world")


def _add_ground(plant: MultibodyPlant, friction: float) -> None:
    props = ProximityProperties()
    AddContactMaterial(friction=CoulombFriction(friction, friction), properties=props)
    # A large thin box rather than a HalfSpace: same contact, and no
    # warning from the deformable-contact engine about rigid half spaces.
    ground = Box(GROUND_SIZE, GROUND_SIZE, 1.0)
    X_WG = RigidTransform([0, 0, -0.5])
    plant.RegisterCollisionGeometry(plant.world_body(), X_WG, ground, "ground_collision", props)
    plant.RegisterVisualGeometry(plant.world_body(), X_WG, ground, "ground_visual",
                                 np.array([0.6, 0.65, 0.6, 1.0]))


def add_springs(plant: MultibodyPlant, instance, config: CassieConfig) -> list[RevoluteSpring]:
    """Knee and heel springs (URDF cannot carry them) at zero nominal angle."""
    springs = []
    for side in names.SIDES:
        for part, k in (("shin", config.knee_spring_stiffness),
                        ("heel_spring", config.heel_spring_stiffness)):
            joint = plant.GetJointByName(names.leg_name(side, part), instance)
            springs.append(plant.AddForceElement(RevoluteSpring(joint, 0.0, k)))
    return springs


def add_loop_closures(plant: MultibodyPlant, instance) -> None:
    """Achilles and plantar rods as rigid distance constraints."""
    for loop in loop_closures():
        plant.AddDistanceConstraint(
            plant.GetBodyByName(loop.body_A, instance), np.asarray(loop.p_AP),
            plant.GetBodyByName(loop.body_B, instance), np.asarray(loop.p_BQ),
            loop.length)


def _filter_collisions(plant: MultibodyPlant, scene_graph: SceneGraph, instance,
                       leg_contact: bool) -> None:
    """The robot's own geometries collide only leg against leg.

    Within a leg, against the pelvis and within the rest of the robot nothing
    collides; with ``leg_contact`` the shin, tarsus and foot capsules of one
    leg collide with the other leg's (as Agility's collision-left/-right
    classes do). A foot's leg-contact capsule never touches the ground.
    """
    inspector = scene_graph.model_inspector()
    robot = GeometrySet()
    legs = {side: GeometrySet() for side in names.SIDES}
    foot_capsules = GeometrySet()
    for body_index in plant.GetBodyIndices(instance):
        body = plant.get_body(body_index)
        geometries = plant.GetCollisionGeometriesForBody(body)
        robot.Add(geometries)
        side, _, part = body.name().partition("_")
        if part not in names.LEG_CONTACT_PARTS:
            continue
        for geometry in geometries:
            name = inspector.GetName(geometry)
            if part == "foot" and names.LEG_CONTACT_SUFFIX not in name:
                continue  # a sole contact sphere: ground only
            legs[side].Add(geometry)
            if part == "foot":
                foot_capsules.Add(geometry)
    ground = GeometrySet(plant.GetCollisionGeometriesForBody(plant.world_body()))
    declaration = (CollisionFilterDeclaration().ExcludeWithin(robot)
                   .ExcludeBetween(foot_capsules, ground))
    if leg_contact:
        declaration.AllowBetween(*(legs[side] for side in names.SIDES))
    scene_graph.collision_filter_manager().Apply(declaration)


def home_positions(plant: MultibodyPlant, pelvis_height: float = facts.HOME_PELVIS_HEIGHT):
    """Plant positions of the home keyframe (pelvis level at the given height, m)."""
    context = plant.CreateDefaultContext()
    pelvis = plant.GetBodyByName(names.PELVIS_BODY)
    plant.SetFreeBodyPose(context, pelvis, RigidTransform([0, 0, pelvis_height]))
    for side in names.SIDES:
        for joint_name, angle in facts.home_joint_angles(side).items():
            plant.GetJointByName(joint_name).set_angle(context, angle)
    return plant.GetPositions(context)


def AddCassie(builder: DiagramBuilder, config: CassieConfig | None = None) -> CassieHandles:
    """Add the Cassie plant (with scene graph and outputs system) to ``builder``."""
    config = config or CassieConfig()
    config.validate()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=config.time_step,
                             discrete_contact_approximation="sap",
                             contact_model="point",
                             penetration_allowance=config.penetration_allowance,
                             sap_near_rigid_threshold=config.sap_near_rigid_threshold),
        builder)
    plant.set_name("cassie_plant")
    scene_graph.set_name("scene_graph")
    instance = Parser(plant).AddModels(str(CASSIE_MODEL_FILE))[0]
    _add_ground(plant, config.ground_friction)
    add_springs(plant, instance, config)
    add_loop_closures(plant, instance)
    for joint_name in names.MOTOR_JOINTS:
        gains = config.gains_for(joint_name)
        actuator = plant.GetJointActuatorByName(names.motor_name(joint_name), instance)
        actuator.set_controller_gains(PdControllerGains(p=gains.kp, d=gains.kd))
    _filter_collisions(plant, scene_graph, instance, config.leg_contact)
    plant.Finalize()
    plant.SetDefaultPositions(instance, home_positions(plant)[:])
    outputs = builder.AddNamedSystem("cassie_outputs", CassieOutputs(plant))
    builder.Connect(plant.get_state_output_port(), outputs.get_input_port())
    return CassieHandles(plant, scene_graph, instance, outputs, config)
