"""Global planner: a collision-free polyline from start to goal.

Grid A* (8-connected, octile heuristic) over the scenario workspace with
every obstacle inflated by ``robot radius + clearance``, followed by
line-of-sight shortcutting so the path is a short list of waypoints. Arches
are not obstacles here: the local planner handles their height limit.

:class:`GlobalPath` answers the local planner's questions: where the robot
is along the path (arc length, m) and which point / heading lies a given
distance further on.
"""

import dataclasses
import heapq
import math

import numpy as np

from drake_cassie.navigation.scenario import Scenario, ScenarioError


class NoPathError(RuntimeError):
    """The global planner found no collision-free path."""


@dataclasses.dataclass
class GlobalPlannerConfig:
    """Grid A* parameters.

    Attributes:
        resolution: grid cell size (m).
        clearance: extra distance kept from every inflated obstacle surface
            (m), on top of the robot radius (the safety buffer belongs here).
    """

    resolution: float = 0.05
    clearance: float = 0.2


class GlobalPath:
    """A polyline in the world frame with arc-length queries.

    Args:
        waypoints: (M, 2) points [x, y] in W (m), M >= 2, consecutive points distinct.
    """

    def __init__(self, waypoints):
        waypoints = np.asarray(waypoints, dtype=float)
        if waypoints.ndim != 2 or waypoints.shape[1] != 2 or waypoints.shape[0] < 2:
            raise ValueError(f"waypoints must have shape (M >= 2, 2); received {waypoints.shape}")
        segments = np.diff(waypoints, axis=0)
        lengths = np.linalg.norm(segments, axis=1)
        keep = np.concatenate([[True], lengths > 1e-9])
        self.waypoints = waypoints[keep]
        if self.waypoints.shape[0] < 2:
            self.waypoints = np.vstack([waypoints[0], waypoints[-1] + [1e-6, 0.0]])
        self._segments = np.diff(self.waypoints, axis=0)
        self._lengths = np.linalg.norm(self._segments, axis=1)
        self.arc_lengths = np.concatenate([[0.0], np.cumsum(self._lengths)])

    @property
    def length(self) -> float:
        """Total length (m)."""
        return float(self.arc_lengths[-1])

    def project(self, p_W) -> float:
        """Arc length (m) of the path point closest to ``p_W`` [x, y]."""
        p = np.asarray(p_W, dtype=float)
        relative = p - self.waypoints[:-1]
        t = np.clip(np.einsum("ij,ij->i", relative, self._segments) / self._lengths**2, 0.0, 1.0)
        closest = self.waypoints[:-1] + t[:, None] * self._segments
        index = int(np.argmin(np.linalg.norm(closest - p, axis=1)))
        return float(self.arc_lengths[index] + t[index] * self._lengths[index])

    def point_at(self, arc_length) -> np.ndarray:
        """Points [x, y] (m) at arc lengths (clipped to [0, length]); shape (..., 2)."""
        s = np.clip(np.asarray(arc_length, dtype=float), 0.0, self.length)
        index = np.clip(np.searchsorted(self.arc_lengths, s, side="right") - 1,
                        0, len(self._lengths) - 1)
        t = (s - self.arc_lengths[index]) / self._lengths[index]
        return self.waypoints[index] + t[..., None] * self._segments[index]

    def heading_at(self, arc_length) -> np.ndarray:
        """Direction of travel (rad) of the segment containing each arc length."""
        s = np.clip(np.asarray(arc_length, dtype=float), 0.0, self.length)
        index = np.clip(np.searchsorted(self.arc_lengths, s, side="right") - 1,
                        0, len(self._lengths) - 1)
        segment = self._segments[index]
        return np.arctan2(segment[..., 1], segment[..., 0])


def _segment_clear(a, b, centers, inflated_radii) -> bool:
    """True if segment a-b stays outside every inflated circle."""
    if centers.size == 0:
        return True
    ab = b - a
    denominator = max(float(ab @ ab), 1e-12)
    t = np.clip(((centers - a) @ ab) / denominator, 0.0, 1.0)
    closest = a + t[:, None] * ab
    return bool(np.all(np.linalg.norm(centers - closest, axis=1) > inflated_radii))


def plan_global_path(scenario: Scenario, start_position=None, config: GlobalPlannerConfig = None
                     ) -> GlobalPath:
    """A collision-free path from ``start_position`` (default: the scenario's) to the goal.

    Raises:
        ScenarioError: start or goal inside an inflated obstacle.
        NoPathError: the free space does not connect start and goal.
    """
    config = config or GlobalPlannerConfig()
    if not config.resolution > 0.0:
        raise ValueError(f"resolution must be > 0 m; received {config.resolution}")
    start = np.asarray(scenario.start.position if start_position is None else start_position,
                       dtype=float)
    goal = np.asarray(scenario.goal.position, dtype=float)
    centers = scenario.obstacle_centers
    inflated = scenario.obstacle_radii + scenario.robot_radius + config.clearance
    for what, point in (("start", start), ("goal", goal)):
        distance = np.linalg.norm(centers - point, axis=1) - inflated
        if np.any(distance <= 0.0):
            name = scenario.obstacles[int(np.argmin(distance))].name
            raise ScenarioError(
                f"{what} {point.round(3).tolist()} is within the inflated obstacle '{name}' "
                f"(robot radius {scenario.robot_radius} m + clearance {config.clearance} m)")

    lower = np.asarray(scenario.workspace.lower, dtype=float)
    upper = np.asarray(scenario.workspace.upper, dtype=float)
    shape = np.ceil((upper - lower) / config.resolution).astype(int) + 1
    grid_x = lower[0] + config.resolution * np.arange(shape[0])
    grid_y = lower[1] + config.resolution * np.arange(shape[1])
    X, Y = np.meshgrid(grid_x, grid_y, indexing="ij")
    occupied = np.zeros(shape, dtype=bool)
    for center, radius in zip(centers, inflated):
        occupied |= np.hypot(X - center[0], Y - center[1]) <= radius

    def to_cell(p):
        return tuple(np.clip(np.round((p - lower) / config.resolution).astype(int), 0, shape - 1))

    start_cell, goal_cell = to_cell(start), to_cell(goal)
    occupied[start_cell] = occupied[goal_cell] = False
    moves = [(dx, dy, math.hypot(dx, dy)) for dx in (-1, 0, 1) for dy in (-1, 0, 1)
             if (dx, dy) != (0, 0)]

    def heuristic(cell):
        dx, dy = abs(cell[0] - goal_cell[0]), abs(cell[1] - goal_cell[1])
        return (dx + dy) + (math.sqrt(2.0) - 2.0) * min(dx, dy)

    cost = {start_cell: 0.0}
    parent = {start_cell: None}
    frontier = [(heuristic(start_cell), start_cell)]
    closed = set()
    while frontier:
        _, cell = heapq.heappop(frontier)
        if cell in closed:
            continue
        if cell == goal_cell:
            break
        closed.add(cell)
        for dx, dy, step in moves:
            neighbour = (cell[0] + dx, cell[1] + dy)
            if not (0 <= neighbour[0] < shape[0] and 0 <= neighbour[1] < shape[1]):
                continue
            if occupied[neighbour] or neighbour in closed:
                continue
            new_cost = cost[cell] + step
            if new_cost < cost.get(neighbour, math.inf):
                cost[neighbour] = new_cost
                parent[neighbour] = cell
                heapq.heappush(frontier, (new_cost + heuristic(neighbour), neighbour))
    else:
        raise NoPathError(f"no collision-free path from {start.round(3).tolist()} to "
                          f"{goal.round(3).tolist()} at grid resolution {config.resolution} m")
    if goal_cell not in parent:
        raise NoPathError(f"no collision-free path from {start.round(3).tolist()} to "
                          f"{goal.round(3).tolist()}")

    cells = []
    cell = goal_cell
    while cell is not None:
        cells.append(cell)
        cell = parent[cell]
    cells.reverse()
    points = [start] + [lower + config.resolution * np.array(c) for c in cells[1:-1]] + [goal]

    # Line-of-sight shortcutting: keep the farthest visible point each time.
    simplified = [points[0]]
    index = 0
    while index < len(points) - 1:
        farthest = index + 1
        for candidate in range(len(points) - 1, index + 1, -1):
            if _segment_clear(points[index], points[candidate], centers, inflated):
                farthest = candidate
                break
        simplified.append(points[farthest])
        index = farthest
    return GlobalPath(np.array(simplified))
