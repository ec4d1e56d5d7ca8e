"""Fall detection: end a simulation as soon as Cassie is down.

A fall is the pelvis origin below ``min_pelvis_height`` (m), the pelvis
tilted more than ``max_tilt`` (rad) from upright, or any geometry of a
non-foot body touching the ground. ``FallMonitor`` plugs into
``Simulator.set_monitor`` and stops the run with a failed status whose
message names the cause; ``FallMonitor.advance(simulator, t)`` turns that
into a ``FallDetected`` error (other simulator errors pass through).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import Context, Diagram, EventStatus

from drake_cassie import names
from drake_cassie.robot.cassie_plant import CassieHandles


class FallDetected(RuntimeError):
    """Cassie fell; the message says when and why."""


@dataclasses.dataclass
class FallCriteria:
    min_pelvis_height: float = 0.55  # m
    max_tilt: float = 0.7  # rad (40 deg) between pelvis z axis and world z
    check_period: float = 0.01  # s of simulated time between checks


def pelvis_tilt(R_WP: np.ndarray) -> float:
    """Angle (rad) between the pelvis z axis and the world's vertical."""
    return float(np.arccos(np.clip(R_WP[2, 2], -1.0, 1.0)))


class FallMonitor:
    """``Simulator`` monitor: returns a failed ``EventStatus`` on a fall."""

    def __init__(self, diagram: Diagram, cassie: CassieHandles,
                 criteria: FallCriteria | None = None):
        self._diagram = diagram
        self._plant = cassie.plant
        self._criteria = criteria or FallCriteria()
        self._pelvis = cassie.plant.GetBodyByName(names.PELVIS_BODY)
        allowed = {self._plant.GetBodyByName(b).index() for b in names.FOOT_CONTACT_BODIES}
        self._body_of_geometry = {}
        for body_index in self._plant.GetBodyIndices(cassie.model_instance):
            body = self._plant.get_body(body_index)
            if body_index in allowed:
                continue
            for g in self._plant.GetCollisionGeometriesForBody(body):
                self._body_of_geometry[g] = body.name()
        self._ground = set(self._plant.GetCollisionGeometriesForBody(
            self._plant.world_body()))
        self.fall_time: float | None = None
        self.reason: str | None = None
        self._next_check_time = 0.0

    def check(self, root_context: Context) -> str | None:
        """The reason Cassie is down, or None while upright."""
        ctx = self._plant.GetMyContextFromRoot(root_context)
        X_WP = self._plant.EvalBodyPoseInWorld(ctx, self._pelvis)
        z = X_WP.translation()[2]
        if not np.isfinite(z):
            return "non-finite pelvis state"
        if z < self._criteria.min_pelvis_height:
            return f"pelvis height {z:.3f} m below {self._criteria.min_pelvis_height} m"
        tilt = pelvis_tilt(X_WP.rotation().matrix())
        if tilt > self._criteria.max_tilt:
            return f"pelvis tilt {np.degrees(tilt):.1f} deg above " \
                   f"{np.degrees(self._criteria.max_tilt):.1f} deg"
        contacts = self._plant.get_contact_results_output_port().Eval(ctx)
        for i in range(contacts.num_point_pair_contacts()):
            info = contacts.point_pair_contact_info(i)
            pair = info.point_pair()
            for g, other in ((pair.id_A, pair.id_B), (pair.id_B, pair.id_A)):
                if g in self._body_of_geometry and other in self._ground:
                    return f"{self._body_of_geometry[g]} touched the ground"
        return None

    def reset(self) -> None:
        """Forget a detected fall (for a simulator whose context is reset to a new start)."""
        self.fall_time = None
        self.reason = None
        self._next_check_time = 0.0

    def advance(self, simulator, t: float) -> None:
        """``simulator.AdvanceTo(t)``; raises FallDetected (time, reason) on a fall."""
        try:
            simulator.AdvanceTo(t)
        except RuntimeError as error:
            if self.fall_time is None:
                raise
            raise FallDetected(f"fall at t = {self.fall_time:.3f} s: {self.reason}") from error

    def __call__(self, root_context: Context) -> EventStatus:
        # The monitor runs after every plant step; checking at a slower,
        # fixed rate keeps its cost negligible.
        if root_context.get_time() < self._next_check_time:
            return EventStatus.Succeeded()
        self._next_check_time = root_context.get_time() + self._criteria.check_period
        reason = self.check(root_context)
        if reason is None:
            return EventStatus.Succeeded()
        self.fall_time = root_context.get_time()
        self.reason = reason
        return EventStatus.Failed(self._diagram, f"fall at t = {self.fall_time:.3f} s: {reason}")
