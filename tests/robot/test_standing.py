"""Cassie stands under the standing controller; falls are detected; diagrams export."""

import shutil

import pytest
from pydrake.systems.analysis import Simulator

from drake_cassie.diagrams import MakeStandingDiagram, StandingDiagramConfig
from drake_cassie.control.standing import StandingControllerConfig
from drake_cassie.experiments.export_diagrams import write_diagram
from drake_cassie.experiments.stand import run_standing
from drake_cassie.robot.fall_detection import FallDetected, FallMonitor


@pytest.mark.slow
@pytest.mark.parametrize("height", [0.9, 1.0], ids=lambda h: f"{h}m")
def test_stands_from_home_pose(height):
    """From the home pose, the pelvis settles within 1 cm of the command and tilts < 2 deg."""
    record = run_standing(height, duration=3.0, start="home", settle=2.0)
    assert record.fell_at is None
    assert record.max_height_error < 0.01
    assert record.max_tilt_deg < 2.0


def test_fall_is_detected_when_the_balance_term_pushes_the_wrong_way():
    """A destabilising ankle gain makes Cassie fall, and the monitor stops the run with a reason."""
    built = MakeStandingDiagram(StandingDiagramConfig(
        controller=StandingControllerConfig(com_position_gain=+4.0, com_velocity_gain=+0.4)))
    simulator = Simulator(built.diagram)
    monitor = FallMonitor(built.diagram, built.cassie)
    simulator.set_monitor(monitor)
    with pytest.raises(FallDetected, match="fall at t ="):
        monitor.advance(simulator, 6.0)
    assert monitor.fall_time is not None and monitor.fall_time < 6.0
    assert monitor.reason


def test_nan_height_command_is_rejected():
    """A NaN height command raises an error that says the command is not finite."""
    built = MakeStandingDiagram(StandingDiagramConfig(pelvis_height=float("nan")))
    with pytest.raises(Exception, match="command is not finite"):
        Simulator(built.diagram).AdvanceTo(0.05)


@pytest.mark.skipif(shutil.which("dot") is None, reason="graphviz dot not installed")
def test_standing_diagram_export_names_its_systems(tmp_path):
    """The exported .dot names the plant, the controller and the outputs system; .svg renders."""
    dot_path, svg_path = write_diagram(MakeStandingDiagram().diagram, tmp_path / "standing")
    text = dot_path.read_text()
    for name in ("cassie_plant", "standing_controller", "cassie_outputs", "scene_graph"):
        assert name in text
    assert svg_path.read_text().lstrip().startswith(("<?xml", "<svg"))
