"""Leg-leg contact: the two legs collide (shin, tarsus, foot), nothing within a leg."""

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_cassie import names
from drake_cassie.robot.cassie_plant import AddCassie, CassieConfig


def _one_step_in_the_air(hip_roll: float, leg_contact: bool = True):
    """(diagram, cassie, simulator) one plant step after a pose with the feet 0.5 m up."""
    builder = DiagramBuilder()
    cassie = AddCassie(builder, CassieConfig(leg_contact=leg_contact))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    plant = cassie.plant
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetFreeBodyPose(context, plant.GetBodyByName(names.PELVIS_BODY),
                          RigidTransform([0.0, 0.0, 1.5]))
    for side, sign in (("left", 1.0), ("right", -1.0)):  # hip roll mirrors across the legs
        plant.GetJointByName(names.leg_name(side, "hip_roll")).set_angle(context, sign * hip_roll)
    for port in (cassie.desired_motor_state_input, cassie.feedforward_torque_input):
        port.FixValue(context, np.zeros(port.size()))
    simulator.AdvanceTo(cassie.config.time_step)
    return diagram, cassie, simulator


def _contact_pairs_after_one_step(hip_roll: float, leg_contact: bool = True):
    """Body pairs in contact (and force, N) one plant step after a pose in the air."""
    _, cassie, simulator = _one_step_in_the_air(hip_roll, leg_contact)
    plant = cassie.plant
    contacts = plant.get_contact_results_output_port().Eval(
        plant.GetMyContextFromRoot(simulator.get_context()))
    pairs = []
    for i in range(contacts.num_point_pair_contacts()):
        info = contacts.point_pair_contact_info(i)
        pairs.append((plant.get_body(info.bodyA_index()).name(),
                      plant.get_body(info.bodyB_index()).name(),
                      float(np.linalg.norm(info.contact_force()))))
    return pairs


def test_crossed_legs_push_each_other_apart():
    """Legs crossed by 0.2 rad of hip roll each: contact forces act between left and right bodies only."""
    pairs = _contact_pairs_after_one_step(hip_roll=-0.2)
    assert pairs, "crossed legs produced no contact"
    sides = {tuple(sorted(name.split("_", 1)[0] for name in pair[:2])) for pair in pairs}
    assert sides == {("left", "right")}, pairs
    parts = {name.split("_", 1)[1] for pair in pairs for name in pair[:2]}
    assert parts <= set(names.LEG_CONTACT_PARTS)
    assert max(force for *_, force in pairs) > 100.0


def test_legs_apart_do_not_touch():
    """At the home hip roll (legs apart, feet in the air) there is no contact at all."""
    assert _contact_pairs_after_one_step(hip_roll=0.0) == []


def test_leg_contact_off_filters_all_self_collision():
    """CassieConfig(leg_contact=False) keeps the legs passing through each other."""
    assert _contact_pairs_after_one_step(hip_roll=-0.2, leg_contact=False) == []


@pytest.mark.parametrize("leg_contact", [True, False], ids=["leg_contact", "no_leg_contact"])
def test_only_leg_capsules_are_self_collision_candidates(leg_contact):
    """Collision candidates within the robot pair a left shin/tarsus/foot capsule with a right one; no sole sphere."""
    builder = DiagramBuilder()
    cassie = AddCassie(builder, CassieConfig(leg_contact=leg_contact))
    inspector = cassie.scene_graph.model_inspector()
    plant = cassie.plant
    robot_pairs = []
    for a, b in inspector.GetCollisionCandidates():
        bodies = [plant.GetBodyFromFrameId(inspector.GetFrameId(g)) for g in (a, b)]
        if any(body.index() == plant.world_body().index() for body in bodies):
            continue
        robot_pairs.append((bodies[0].name(), bodies[1].name(),
                            inspector.GetName(a), inspector.GetName(b)))
    if not leg_contact:
        assert robot_pairs == []
        return
    assert robot_pairs
    for body_a, body_b, geometry_a, geometry_b in robot_pairs:
        assert {body_a.split("_", 1)[0], body_b.split("_", 1)[0]} == {"left", "right"}
        assert {body_a.split("_", 1)[1], body_b.split("_", 1)[1]} <= set(names.LEG_CONTACT_PARTS)
        assert "foot_contact" not in geometry_a + geometry_b  # sole spheres meet the ground only
    touched = {b for pair in robot_pairs for b in pair[:2]}
    assert touched == {names.leg_name(s, p) for s in names.SIDES for p in names.LEG_CONTACT_PARTS}


def test_foot_leg_capsule_never_meets_the_ground():
    """The feet touch the ground through their sole spheres only (the leg capsule is filtered)."""
    builder = DiagramBuilder()
    cassie = AddCassie(builder, CassieConfig(leg_contact=True))
    inspector = cassie.scene_graph.model_inspector()
    for a, b in inspector.GetCollisionCandidates():
        pair = inspector.GetName(a) + inspector.GetName(b)
        if names.LEG_CONTACT_SUFFIX in pair:
            assert "ground" not in pair


def test_leg_contact_is_not_a_fall():
    """The fall monitor counts only robot-ground contact: legs pressed together are no fall."""
    from drake_cassie.robot.fall_detection import FallMonitor
    diagram, cassie, simulator = _one_step_in_the_air(hip_roll=-0.2)
    assert _contact_pairs_after_one_step(hip_roll=-0.2)
    assert FallMonitor(diagram, cassie).check(simulator.get_context()) is None
