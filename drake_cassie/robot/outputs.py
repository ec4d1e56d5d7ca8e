"""The walker's measured outputs, computed from Cassie's plant state."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_cassie import names


def yaw_from_quaternion(w: float, x: float, y: float, z: float) -> float:
    """Heading (rad) of a rotation given as a unit quaternion (z-y-x yaw)."""
    return float(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


class CassieOutputs(LeafSystem):
    """The quantities the project identifies and plans with.

    ::

        cassie_state --> CassieOutputs --> measured_outputs (4)
                                      --> pose_world (3)

    measured_outputs = [vx, vy, z, yaw_rate]:
      vx, vy: pelvis-origin velocity (m/s) expressed in the heading frame H
        (the world frame turned by the pelvis yaw about world z);
      z: pelvis-origin height above the ground plane z = 0 (m);
      yaw_rate: pelvis angular velocity about world z (rad/s).
    pose_world = [x, y, yaw]: pelvis-origin position in the world (m) and
      heading (rad).
    """

    def __init__(self, plant: MultibodyPlant):
        super().__init__()
        pelvis = plant.GetBodyByName(names.PELVIS_BODY)
        self._q_start = pelvis.floating_positions_start()
        self._v_start = plant.num_positions() + pelvis.floating_velocities_start_in_v()
        self._state_port = self.DeclareVectorInputPort(
            "cassie_state", plant.num_positions() + plant.num_velocities())
        self.DeclareVectorOutputPort("measured_outputs", BasicVector(4),
                                     self.CalcMeasuredOutputs)
        self.DeclareVectorOutputPort("pose_world", BasicVector(3), self.CalcPoseWorld)

    def _pelvis(self, context):
        x = self._state_port.Eval(context)
        q = x[self._q_start:self._q_start + 7]
        v = x[self._v_start:self._v_start + 6]
        return q, v

    def CalcMeasuredOutputs(self, context, output):
        q, v = self._pelvis(context)
        yaw = yaw_from_quaternion(*q[:4])
        c, s = np.cos(yaw), np.sin(yaw)
        vx_w, vy_w = v[3], v[4]
        output.SetFromVector([c * vx_w + s * vy_w, -s * vx_w + c * vy_w, q[6], v[2]])

    def CalcPoseWorld(self, context, output):
        q, _ = self._pelvis(context)
        output.SetFromVector([q[4], q[5], yaw_from_quaternion(*q[:4])])
