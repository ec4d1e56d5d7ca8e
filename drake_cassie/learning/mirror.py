"""Left-right (sagittal) mirror images of logged walking: twice the states per rollout.

Cassie is built symmetric about the pelvis's x-z plane, and the walking
expert treats its legs alike: its gait is timed by the clock alone (left
stance in even steps, right stance in odd ones, a step every half gait
period). So the mirror image of a walked rollout -- every body reflected
through the world x-z plane, the left leg's joints swapped with the right's,
the command's lateral speed and yaw rate negated, and the clock moved on by
half a gait period so the other leg stands -- is a rollout the expert could
have walked, and the mirror image of its targets is what it would have done.

:class:`SagittalMirror` builds that map for a plant from its kinematics:
left_* and right_* joints are paired by name, and the sign of each pair
(the two legs' joint frames are not mirror images of each other, so some
joint angles keep their sign and others flip) is read off the bodies'
positions: the sign is the one for which the mirrored left leg lies where
the right leg is. A plant that is not symmetric (unpaired joints, unequal
masses, no sign that mirrors a leg) gets an error that names the joint.

Floating base (Drake's quaternion joint, world frame W): position
(x, y, z) -> (x, -y, z); orientation R -> M R M with M = diag(1, -1, 1),
i.e. quaternion (w, x, y, z) -> (w, -x, y, -z); angular velocity (a
pseudo-vector) w -> -M w; translational velocity v -> M v.

``python -m drake_cassie.learning.refit --mirror`` trains on each rollout
and its mirror image (tests: ``tests/learning/test_learning_mirror.py``,
including the expert's own labels on mirrored states).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointIndex

from drake_cassie.learning.dataset import Dataset
from drake_cassie.names import MOTOR_JOINTS

SIGN_TEST_ANGLE = 0.3  # rad, the probe angle of each joint pair's sign test
# m, how far a mirrored body origin or centre of mass may lie from its partner's
# (Agility's published pelvis centre of mass is 0.35 mm off the x-z plane).
SYMMETRY_TOLERANCE = 1e-3
MASS_TOLERANCE = 1e-9  # kg
COMMAND_SIGNS = np.array([1.0, -1.0, 1.0, -1.0])  # [vx_d, vy_d, z_d, yaw_rate_d]


class MirrorError(ValueError):
    """The plant (or an array) does not have the left-right symmetry a mirror needs."""


@dataclasses.dataclass(frozen=True)
class _IndexMap:
    """out[..., i] = sign[i] * in[..., source[i]]."""

    source: np.ndarray
    sign: np.ndarray

    def __call__(self, values: np.ndarray) -> np.ndarray:
        return values[..., self.source] * self.sign


class SagittalMirror:
    """The left-right mirror of Cassie's plant states, commands and motor targets."""

    def __init__(self, plant: MultibodyPlant):
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        nq, nv = plant.num_positions(), plant.num_velocities()
        self.num_states = nq + nv
        q_source, q_sign = np.arange(nq), np.ones(nq)
        v_source, v_sign = np.arange(nv), np.ones(nv)
        joints = {}
        self._zero_configuration = None  # joint angles 0, pelvis level at W's origin
        for i in range(plant.num_joints()):
            joint = plant.get_joint(JointIndex(i))
            if joint.num_positions() == 7 and joint.num_velocities() == 6:  # the floating base
                q0, v0 = joint.position_start(), joint.velocity_start()
                self._zero_configuration = np.zeros(nq)
                self._zero_configuration[q0] = 1.0
                q_sign[q0:q0 + 7] = [1, -1, 1, -1, 1, -1, 1]
                v_sign[v0:v0 + 6] = [-1, 1, -1, 1, -1, 1]
            elif joint.num_positions() == 1:
                joints[joint.name()] = joint
                self._instance = joint.model_instance()
            elif joint.num_positions() != 0:
                raise MirrorError(f"joint '{joint.name()}' ({joint.type_name()}) has "
                                  f"{joint.num_positions()} positions; the mirror knows only "
                                  "the floating base and one-degree-of-freedom joints")
        if self._zero_configuration is None:
            raise MirrorError("the plant has no floating base to mirror")
        self._pairs = self._pair_joints(joints)
        error = self._mirror_error(self._zero_configuration, self._zero_configuration)
        if error > SYMMETRY_TOLERANCE:
            raise MirrorError(f"with every joint angle 0 the plant is not left-right symmetric "
                              f"(a mirrored body lies {error:.2e} m from its partner)")
        self.joint_signs: dict[str, float] = {}
        for left, right in self._pairs:
            sign = self._pair_sign(left, right)
            self.joint_signs[left.name()] = self.joint_signs[right.name()] = sign
            for a, b in ((left, right), (right, left)):
                q_source[a.position_start()] = b.position_start()
                q_sign[a.position_start()] = sign
                v_source[a.velocity_start()] = b.velocity_start()
                v_sign[a.velocity_start()] = sign
        self._q = _IndexMap(q_source, q_sign)
        self._v = _IndexMap(v_source, v_sign)
        motor_index = {name: i for i, name in enumerate(MOTOR_JOINTS)}
        self._motors = _IndexMap(
            np.array([motor_index[_partner(name)] for name in MOTOR_JOINTS]),
            np.array([self.joint_signs[name] for name in MOTOR_JOINTS]))

    # ----- the maps ------------------------------------------------------
    def plant_states(self, states: np.ndarray) -> np.ndarray:
        """Mirror images of plant states [q; v] (..., nq + nv), Drake's order."""
        states = np.asarray(states, dtype=float)
        if states.shape[-1] != self.num_states:
            raise MirrorError(f"plant states have {states.shape[-1]} entries; the plant has "
                              f"{self.num_states}")
        nq = self._plant.num_positions()
        return np.concatenate([self._q(states[..., :nq]), self._v(states[..., nq:])], axis=-1)

    @staticmethod
    def commands(commands: np.ndarray) -> np.ndarray:
        """Mirror images of commands [vx_d, vy_d, z_d, yaw_rate_d] (..., 4)."""
        commands = np.asarray(commands, dtype=float)
        if commands.shape[-1] != 4:
            raise MirrorError(f"commands have {commands.shape[-1]} entries; expected 4")
        return commands * COMMAND_SIGNS

    def motor_targets(self, targets: np.ndarray) -> np.ndarray:
        """Mirror images of motor position targets (..., 10), ``MOTOR_JOINTS`` order (rad)."""
        targets = np.asarray(targets, dtype=float)
        if targets.shape[-1] != len(MOTOR_JOINTS):
            raise MirrorError(f"motor targets have {targets.shape[-1]} entries; expected "
                              f"{len(MOTOR_JOINTS)}")
        return self._motors(targets)

    def rollout(self, arrays: dict[str, np.ndarray], gait_period: float) -> dict[str, np.ndarray]:
        """The mirror image of one logged rollout (``Dataset`` arrays).

        Times move on by half a gait period (s), so the gait clock has the
        other leg in stance; the labels are the mirrored expert targets.
        """
        return {"times": np.asarray(arrays["times"], dtype=float) + 0.5 * gait_period,
                "plant_states": self.plant_states(arrays["plant_states"]),
                "commands": self.commands(arrays["commands"]),
                "applied_targets": self.motor_targets(arrays["applied_targets"]),
                "expert_targets": self.motor_targets(arrays["expert_targets"])}

    # ----- building the map ----------------------------------------------
    def body_points(self, positions: np.ndarray) -> dict[str, np.ndarray]:
        """World origin and centre of mass (m) of every body at ``positions``, by body name."""
        plant, context = self._plant, self._context
        plant.SetPositions(context, positions)
        points = {}
        for body in (plant.get_body(i) for i in plant.GetBodyIndices(self._instance)):
            X_WB = plant.EvalBodyPoseInWorld(context, body)
            com = body.CalcCenterOfMassInBodyFrame(context)
            points[body.name()] = np.array([X_WB.translation(), X_WB.multiply(com)])
        return points

    @staticmethod
    def _pair_joints(joints: dict) -> list[tuple]:
        pairs = []
        for name, joint in sorted(joints.items()):
            if "left_" in name:
                partner = _partner(name)
                if partner not in joints:
                    raise MirrorError(f"joint '{name}' has no partner '{partner}'")
                pairs.append((joint, joints[partner]))
            elif "right_" in name:
                if _partner(name) not in joints:
                    raise MirrorError(f"joint '{name}' has no partner '{_partner(name)}'")
            else:
                raise MirrorError(f"joint '{name}' is on neither side (no left_/right_ in its "
                                  "name); the mirror cannot place it")
        if not pairs:
            raise MirrorError("the plant has no left_/right_ joint pairs to mirror")
        return pairs

    def _mirror_error(self, positions_a: np.ndarray, positions_b: np.ndarray) -> float:
        """Largest distance (m) of a mirrored body of configuration a from its partner in b."""
        a, b = self.body_points(positions_a), self.body_points(positions_b)
        flip = np.array([1.0, -1.0, 1.0])
        worst = 0.0
        for name, points in a.items():
            partner = _partner(name) if ("left_" in name or "right_" in name) else name
            if partner not in b:
                raise MirrorError(f"body '{name}' has no partner '{partner}'")
            worst = max(worst, float(np.abs(points * flip - b[partner]).max()))
        return worst

    def _pair_sign(self, left, right) -> float:
        if abs(left.child_body().default_mass()
               - right.child_body().default_mass()) > MASS_TOLERANCE:
            raise MirrorError(f"bodies '{left.child_body().name()}' and "
                              f"'{right.child_body().name()}' have unequal masses")
        base = self._zero_configuration
        errors = {}
        for sign in (1.0, -1.0):
            a, b = base.copy(), base.copy()
            a[left.position_start()] += SIGN_TEST_ANGLE
            b[right.position_start()] += sign * SIGN_TEST_ANGLE
            errors[sign] = self._mirror_error(a, b)
        sign = min(errors, key=errors.get)
        if errors[sign] > SYMMETRY_TOLERANCE:
            raise MirrorError(f"no sign of '{right.name()}' mirrors '{left.name()}' (bodies "
                              f"{errors[1.0]:.2e} m / {errors[-1.0]:.2e} m from their partners)")
        return sign


def with_mirror_images(dataset: Dataset, mirror: SagittalMirror, gait_period: float) -> Dataset:
    """``dataset``'s rollouts followed by their mirror images (same tags): twice the ticks."""
    return dataset.joined(dataset.mapped(lambda arrays: mirror.rollout(arrays, gait_period)))


def training_data(plant: MultibodyPlant, gait_period: float, mirror: bool):
    """What a fit trains on, as a function of a dataset: the dataset itself, or with
    ``mirror`` the dataset and its mirror images (``refit --mirror``, ``train --mirror``)."""
    if not mirror:
        return lambda dataset: dataset
    sagittal = SagittalMirror(plant)
    return lambda dataset: with_mirror_images(dataset, sagittal, gait_period)


def _partner(name: str) -> str:
    if "left_" in name:
        return name.replace("left_", "right_", 1)
    if "right_" in name:
        return name.replace("right_", "left_", 1)
    return name
