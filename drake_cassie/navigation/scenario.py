"""Navigation scenarios: cylindrical obstacles, height-limited arches, a goal.

A scenario is one typed tree of dataclasses loaded from YAML with
``pydrake.common.yaml.yaml_load_typed`` (unknown keys are errors), then
checked by :func:`validate_scenario`, which raises :class:`ScenarioError`
naming the offending entry.

Frames and units: every position is the horizontal position of a point in
the world frame W (metres, ``[x, y]``); yaw is the heading about world +z
(rad, counter-clockwise from +x); heights are pelvis heights above the ground
(m), the walker's ``z`` output.

The robot is over-approximated by a vertical cylinder of ``robot_radius``
(as in the paper's NMPC-DCBF), obstacles by cylinders. An arch is a
rectangular footprint the robot may walk through only while its walking
height stays below ``max_walking_height``.
"""

import dataclasses
import math
import typing
from dataclasses import field
from pathlib import Path

import numpy as np

from pydrake.common.yaml import yaml_load_typed

from drake_cassie import paths

PAPER_ARCH_SCENARIO_FILE = paths.SCENARIOS_DIR / "paper_arch.yaml"
"""The paper's case study: two obstacles with an arch between them, then the goal."""


class ScenarioError(ValueError):
    """A scenario file is malformed or describes an impossible task."""


@dataclasses.dataclass
class CylinderObstacle:
    """A vertical cylinder the robot must not touch.

    Attributes:
        name: unique label used in messages and plots.
        center: [x, y] of the axis in W (m).
        radius: cylinder radius (m).
    """

    name: str = ""
    center: list[float] = field(default_factory=lambda: [0.0, 0.0])
    radius: float = 0.5


@dataclasses.dataclass
class Arch:
    """A height-limited passage: a rectangle in the ground plane with a roof.

    While the robot's cylinder overlaps the footprint, its walking height (the
    walker's ``z`` output) must stay below ``max_walking_height``.

    Attributes:
        name: unique label.
        center: [x, y] of the footprint centre in W (m).
        length: footprint extent along the arch axis (m), the direction of travel.
        width: footprint extent across the axis (m).
        yaw: direction of the arch axis from world +x (rad).
        max_walking_height: pelvis height that just clears the roof (m).
    """

    name: str = ""
    center: list[float] = field(default_factory=lambda: [0.0, 0.0])
    length: float = 1.0
    width: float = 1.0
    yaw: float = 0.0
    max_walking_height: float = 0.8

    @property
    def rotation_WA(self) -> np.ndarray:
        """2x2 rotation from the arch frame A (x along the axis) to W."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([[c, -s], [s, c]])

    @property
    def half_extents(self) -> np.ndarray:
        """[length / 2, width / 2] (m), in the arch frame."""
        return 0.5 * np.array([self.length, self.width])

    def to_arch_frame(self, p_W: np.ndarray) -> np.ndarray:
        """Positions (..., 2) in W expressed in the arch frame A (origin at the centre)."""
        p_W = np.asarray(p_W, dtype=float)
        return (p_W - np.asarray(self.center)) @ self.rotation_WA

    def distance_to_footprint(self, p_W: np.ndarray) -> np.ndarray:
        """Euclidean distance (m) from points (..., 2) to the footprint; 0 inside."""
        p_A = self.to_arch_frame(p_W)
        outside = np.maximum(np.abs(p_A) - self.half_extents, 0.0)
        return np.linalg.norm(outside, axis=-1)

    def overlaps(self, p_W: np.ndarray, radius: float) -> np.ndarray:
        """True where a disc of ``radius`` (m) centred at p_W overlaps the footprint."""
        return self.distance_to_footprint(p_W) < radius

    def corners_W(self) -> np.ndarray:
        """The footprint's four corners in W (4, 2), counter-clockwise."""
        hx, hy = self.half_extents
        corners_A = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        return corners_A @ self.rotation_WA.T + np.asarray(self.center)


@dataclasses.dataclass
class StartPose:
    """Nominal start of the robot (randomised around it by experiments).

    Attributes:
        position: [x, y] in W (m).
        yaw: heading (rad).
    """

    position: list[float] = field(default_factory=lambda: [0.0, 0.0])
    yaw: float = 0.0


@dataclasses.dataclass
class Goal:
    """Where the robot must go.

    Attributes:
        position: [x, y] in W (m); required (no default).
        tolerance: the goal counts as reached within this distance (m).
    """

    position: list[float] = field(default_factory=lambda: [math.nan, math.nan])
    tolerance: float = 0.25


@dataclasses.dataclass
class Workspace:
    """Axis-aligned bounds of the region the planners may use.

    Attributes:
        lower: [x_min, y_min] in W (m).
        upper: [x_max, y_max] in W (m).
    """

    lower: list[float] = field(default_factory=lambda: [-10.0, -10.0])
    upper: list[float] = field(default_factory=lambda: [10.0, 10.0])


@dataclasses.dataclass
class Scenario:
    """A complete navigation task.

    Attributes:
        name: short label.
        description: free text (source of the numbers).
        robot_radius: radius of the cylinder over-approximating the robot (m).
        nominal_walking_height: commanded walking height away from arches (m).
        workspace: planning bounds.
        start: nominal start pose.
        goal: goal position and tolerance; required (a scenario without
            one is a ScenarioError, not a goal at the origin).
        obstacles: cylinders to avoid.
        arches: height-limited passages.
    """

    name: str = ""
    description: str = ""
    robot_radius: float = 0.3
    nominal_walking_height: float = 0.98
    workspace: Workspace = field(default_factory=Workspace)
    start: StartPose = field(default_factory=StartPose)
    goal: typing.Optional[Goal] = None
    obstacles: list[CylinderObstacle] = field(default_factory=list)
    arches: list[Arch] = field(default_factory=list)

    @property
    def obstacle_centers(self) -> np.ndarray:
        """(num_obstacles, 2) obstacle axes in W (m)."""
        return np.array([o.center for o in self.obstacles], dtype=float).reshape(-1, 2)

    @property
    def obstacle_radii(self) -> np.ndarray:
        """(num_obstacles,) obstacle radii (m)."""
        return np.array([o.radius for o in self.obstacles], dtype=float)

    def obstacle_clearances(self, p_W: np.ndarray) -> np.ndarray:
        """Robot-obstacle surface distances (..., num_obstacles) in m (radii subtracted)."""
        p_W = np.asarray(p_W, dtype=float)[..., None, :]
        centre_distance = np.linalg.norm(p_W - self.obstacle_centers, axis=-1)
        return centre_distance - self.obstacle_radii - self.robot_radius


def load_scenario(filename=PAPER_ARCH_SCENARIO_FILE) -> Scenario:
    """Read and validate a scenario YAML file; raises ScenarioError on any problem."""
    filename = Path(filename)
    if not filename.is_file():
        raise ScenarioError(f"scenario file '{filename}' does not exist")
    return load_scenario_from_string(filename.read_text(), source=str(filename))


def load_scenario_from_string(data: str, *, source: str = "<string>") -> Scenario:
    """Parse and validate scenario YAML text; ``source`` names it in error messages."""
    try:
        scenario = yaml_load_typed(schema=Scenario, data=data)
    except (RuntimeError, ValueError, TypeError, AssertionError) as error:
        raise ScenarioError(f"{source}: malformed scenario: {error}") from error
    validate_scenario(scenario, source=source)
    return scenario


def _check_point(value, what: str) -> None:
    if len(value) != 2 or not all(math.isfinite(v) for v in value):
        raise ScenarioError(f"{what} must be two finite numbers [x, y]; received {value}")


def validate_scenario(scenario: Scenario, *, source: str = "scenario") -> None:
    """Raise ScenarioError if the scenario is inconsistent or the task impossible.

    Checks shapes and signs, unique names, that start and goal lie in the
    workspace, that the goal disc (robot radius) is free of obstacles, and
    that the nominal start is not in collision.
    """
    def fail(message: str):
        raise ScenarioError(f"{source}: {message}")

    if not scenario.robot_radius > 0.0:
        fail(f"robot_radius must be > 0 m; received {scenario.robot_radius}")
    if not scenario.nominal_walking_height > 0.0:
        fail(f"nominal_walking_height must be > 0 m; received {scenario.nominal_walking_height}")
    if scenario.goal is None:
        fail("has no goal; add 'goal: {position: [x, y], tolerance: 0.25}'")
    if all(math.isnan(v) for v in scenario.goal.position):
        fail("goal.position is missing; add 'position: [x, y]' under 'goal'")
    for what, value in (("workspace.lower", scenario.workspace.lower),
                        ("workspace.upper", scenario.workspace.upper),
                        ("start.position", scenario.start.position),
                        ("goal.position", scenario.goal.position)):
        try:
            _check_point(value, what)
        except ScenarioError as error:
            fail(str(error))
    lower, upper = np.array(scenario.workspace.lower), np.array(scenario.workspace.upper)
    if np.any(upper <= lower):
        fail(f"workspace.upper {upper.tolist()} must exceed workspace.lower {lower.tolist()}")
    if not scenario.goal.tolerance > 0.0:
        fail(f"goal.tolerance must be > 0 m; received {scenario.goal.tolerance}")
    for what, point in (("start.position", scenario.start.position),
                        ("goal.position", scenario.goal.position)):
        if np.any(np.array(point) < lower) or np.any(np.array(point) > upper):
            fail(f"{what} {list(point)} lies outside the workspace "
                 f"[{lower.tolist()}, {upper.tolist()}]")

    names = [o.name for o in scenario.obstacles] + [a.name for a in scenario.arches]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        fail(f"obstacle and arch names must be unique; duplicated: {duplicates}")
    for index, obstacle in enumerate(scenario.obstacles):
        label = f"obstacles[{index}] '{obstacle.name}'"
        try:
            _check_point(obstacle.center, f"{label}.center")
        except ScenarioError as error:
            fail(str(error))
        if not obstacle.radius > 0.0:
            fail(f"{label}.radius must be > 0 m; received {obstacle.radius}")
    for index, arch in enumerate(scenario.arches):
        label = f"arches[{index}] '{arch.name}'"
        try:
            _check_point(arch.center, f"{label}.center")
        except ScenarioError as error:
            fail(str(error))
        for attribute in ("length", "width", "max_walking_height"):
            if not getattr(arch, attribute) > 0.0:
                fail(f"{label}.{attribute} must be > 0 m; received {getattr(arch, attribute)}")
        if not math.isfinite(arch.yaw):
            fail(f"{label}.yaw must be finite; received {arch.yaw}")

    goal = np.array(scenario.goal.position)
    for obstacle, clearance in zip(scenario.obstacles, scenario.obstacle_clearances(goal)):
        if clearance <= 0.0:
            fail(f"goal {goal.tolist()} is inside obstacle '{obstacle.name}' (robot radius "
                 f"{scenario.robot_radius} m included; overlap {-clearance:.3f} m)")
    check_start_position(scenario, scenario.start.position, source=source)


def check_start_position(scenario: Scenario, position, *, source: str = "scenario") -> None:
    """Raise ScenarioError if a robot at ``position`` [x, y] (m) would touch an obstacle."""
    position = np.asarray(position, dtype=float)
    for obstacle, clearance in zip(scenario.obstacles, scenario.obstacle_clearances(position)):
        if clearance <= 0.0:
            raise ScenarioError(
                f"{source}: robot starting at {position.round(3).tolist()} is in collision "
                f"with obstacle '{obstacle.name}' (overlap {-clearance:.3f} m)")
