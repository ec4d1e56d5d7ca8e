"""The Cassie plant: model facts, springs, loops, actuators, ports, errors."""

import numpy as np
import pytest
from pydrake.multibody.tree import MultibodyForces
from pydrake.multibody.tree import RevoluteSpring
from pydrake.systems.framework import DiagramBuilder

from drake_cassie import names
from drake_cassie.paths import CASSIE_MODEL_FILE
from drake_cassie.robot import cassie_description as facts
from drake_cassie.robot.cassie_plant import AddCassie, CassieConfig, JointPdGains
from drake_cassie.robot.fixed_point import SolveStandingFixedPoint, plant_springs
from drake_cassie.robot.write_model import cassie_urdf, loop_closures


@pytest.fixture(scope="module")
def cassie():
    builder = DiagramBuilder()
    handles = AddCassie(builder)
    handles.diagram = builder.Build()
    return handles


def test_committed_urdf_is_what_the_writer_writes():
    """models/cassie/cassie.urdf is regenerated from the facts table, not hand-edited."""
    assert CASSIE_MODEL_FILE.read_text() == cassie_urdf()


def test_total_mass_in_published_range(cassie):
    """Total mass is within Cassie's published 31-34 kg and equals the facts table."""
    plant = cassie.plant
    mass = plant.CalcTotalMass(plant.CreateDefaultContext())
    expected = facts.PELVIS.mass + 2 * (sum(b.mass for b in facts.LEFT_LEG)
                                        + sum(r.mass for r in facts.LEFT_RODS))
    assert 31.0 <= mass <= 34.0
    assert mass == pytest.approx(expected, rel=1e-9)


def test_springs_exist_with_published_stiffness(cassie):
    """Knee and heel springs are RevoluteSpring force elements at 1500 / 1250 N*m/rad."""
    plant = cassie.plant
    context = plant.CreateDefaultContext()
    springs = {s.joint().name(): s.GetStiffness(context) for s in plant_springs(plant)}
    assert springs == {
        "left_shin": 1500.0, "left_heel_spring": 1250.0,
        "right_shin": 1500.0, "right_heel_spring": 1250.0}
    assert all(isinstance(s, RevoluteSpring) for s in plant_springs(plant))


def test_spring_torque_acts_in_dynamics(cassie):
    """Deflecting the left knee spring by 0.01 rad produces -15 N*m at that joint."""
    plant = cassie.plant
    context = plant.CreateDefaultContext()
    joint = plant.GetJointByName("left_shin")
    joint.set_angle(context, 0.01)
    forces = MultibodyForces(plant)
    plant.CalcForceElementsContribution(context, forces)
    tau = forces.generalized_forces()
    assert tau[joint.velocity_start()] == pytest.approx(-15.0, rel=1e-6)


def test_actuators_gear_ratio_limits_and_rotor_inertia(cassie):
    """Ten motors with the published gear ratio, joint-side effort limit and reflected inertia."""
    plant = cassie.plant
    assert plant.num_actuators() == 10
    expected_limits = {"hip_roll": 112.5, "hip_yaw": 112.5, "hip_pitch": 195.2,
                       "knee": 195.2, "foot": 45.0}
    for joint_name in names.MOTOR_JOINTS:
        actuator = plant.GetJointActuatorByName(names.motor_name(joint_name))
        part = joint_name.split("_", 1)[1]
        motor = facts.MOTORS[part]
        assert actuator.joint().name() == joint_name
        assert actuator.effort_limit() == pytest.approx(expected_limits[part])
        assert actuator.default_gear_ratio() == motor.gear_ratio
        assert actuator.default_reflected_inertia() == pytest.approx(motor.reflected_inertia)
        assert actuator.has_controller()
    order = [plant.get_joint_actuator(i).name() for i in plant.GetJointActuatorIndices()]
    assert order == list(names.ACTUATORS)


def test_loop_closures_are_constraints(cassie):
    """Two rods per leg are distance constraints of the published lengths."""
    plant = cassie.plant
    assert plant.num_constraints() == 4
    lengths = sorted(params.distance()
                     for params in plant.GetDefaultDistanceConstraintParams().values())
    assert lengths == [0.35012, 0.35012, 0.5012, 0.5012]
    assert sorted(l.length for l in loop_closures()) == lengths


def test_legs_mirror_each_other_at_home(cassie):
    """At the home pose every right-leg body is the sagittal-plane mirror of the left."""
    plant = cassie.plant
    context = plant.CreateDefaultContext()
    for part in names.LEG_BODIES:
        left = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName(f"left_{part}"))
        right = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName(f"right_{part}"))
        p_left = left.translation()
        assert right.translation() == pytest.approx(p_left * [1, -1, 1], abs=1e-4), part


def test_ports_have_the_contract_sizes(cassie):
    """Inputs: 20-D desired motor state, 10-D torque; outputs: 4-D measured, 3-D pose."""
    assert cassie.desired_motor_state_input.size() == 20
    assert cassie.feedforward_torque_input.size() == 10
    assert cassie.measured_outputs.size() == 4
    assert cassie.pose_world.size() == 3
    assert cassie.measured_outputs.get_name() == "measured_outputs"


@pytest.mark.parametrize("height", [0.85, 0.9, 1.0], ids=lambda h: f"{h}m")
def test_fixed_point_balances_and_closes_loops(cassie, height):
    """Static equilibrium: force residual < 1e-6, loop closure error < 1e-6 m, pelvis at height."""
    fp = SolveStandingFixedPoint(cassie.plant, height)
    assert fp.statics_residual < 1e-6
    assert fp.loop_closure_error < 1e-6
    assert fp.constraint_residual < 1e-6
    assert fp.positions[6] == pytest.approx(height)
    weight = cassie.plant.CalcTotalMass(cassie.plant.CreateDefaultContext()) * 9.81
    assert fp.foot_wrenches[:, 5].sum() == pytest.approx(weight, rel=1e-6)
    # Torques within the motors' joint-side limits.
    limits = [cassie.plant.GetJointActuatorByName(a).effort_limit() for a in names.ACTUATORS]
    assert np.all(np.abs(fp.motor_torques) < limits)


@pytest.mark.parametrize("height", [0.8, 1.02], ids=lambda h: f"{h}m")
def test_fixed_point_adds_no_hip_roll_squeeze(cassie, height):
    """The rank-deficient statics are solved without squeeze: hip-roll torques mirror within 0.1 N*m."""
    fp = SolveStandingFixedPoint(cassie.plant, height)
    left, right = (names.ACTUATORS.index(names.leg_name(side, "hip_roll_motor"))
                   for side in names.SIDES)
    assert abs(fp.motor_torques[left] + fp.motor_torques[right]) < 0.1
    assert abs(fp.foot_wrenches[0, 0] + fp.foot_wrenches[1, 0]) < 0.1   # foot roll moments


def test_non_positive_time_step_is_rejected():
    """A zero time step names the field in its error."""
    with pytest.raises(ValueError, match="time_step"):
        AddCassie(DiagramBuilder(), CassieConfig(time_step=0.0))


def test_unknown_joint_name_in_gains_is_rejected():
    """An unknown joint in pd_gains lists the valid names."""
    with pytest.raises(ValueError, match="Unknown joint name 'left_elbow'.*hip_roll"):
        AddCassie(DiagramBuilder(), CassieConfig(pd_gains={"left_elbow": JointPdGains(1, 1)}))


def test_configs_round_trip_through_yaml():
    """The typed config tree loads back from Drake's YAML exactly as dumped."""
    from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

    from drake_cassie.control.walking import WalkingControllerConfig, walking_cassie_config
    from drake_cassie.diagrams import StandingDiagramConfig
    for config in (walking_cassie_config(), WalkingControllerConfig(), StandingDiagramConfig()):
        text = yaml_dump_typed(config)
        assert yaml_load_typed(schema=type(config), data=text) == config
