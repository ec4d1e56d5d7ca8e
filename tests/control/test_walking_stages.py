"""The walking controller's named memory layout."""

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from drake_cassie.control.walking import WalkingController, WalkingMemory, walking_cassie_config
from drake_cassie.robot.cassie_plant import AddCassie


def _layout_indices() -> dict[str, list[int]]:
    """Every named entry of WalkingMemory and the memory indices it covers."""
    indices = {}
    for name, entry in vars(WalkingMemory).items():
        if name.startswith("_") or name == "size":
            continue
        parts = entry if isinstance(entry, tuple) else (entry,)
        indices[name] = [i for part in parts
                         for i in (range(WalkingMemory.size)[part] if isinstance(part, slice)
                                   else [part])]
    return indices


def test_memory_layout_covers_every_index_exactly_once():
    """The named entries tile the memory vector 0 .. size-1 with no gap or overlap."""
    covered = sorted(i for entry in _layout_indices().values() for i in entry)
    assert covered == list(range(WalkingMemory.size))


def test_memory_layout_entry_sizes():
    """Each entry has the size its meaning needs (xyz points, 2 legs x 6 IK joints, ...)."""
    sizes = {name: len(entry) for name, entry in _layout_indices().items()}
    assert sizes == {"started": 1, "step": 1, "lift_off": 3, "footstep": 3, "heading": 1,
                     "speed_integral": 1, "leg_angles": 12, "tracked_command": 4,
                     "touchdown_miss": 4, "touchdown_step": 1, "yaw_rate_integral": 1}


def test_controller_memory_has_the_layout_size_and_accessors_read_it_by_name():
    """The declared memory has WalkingMemory.size entries; swing_plan and tracked_command
    read the named entries."""
    builder = DiagramBuilder()
    cassie = AddCassie(builder, walking_cassie_config())
    controller = WalkingController(cassie.plant)
    context = controller.CreateDefaultContext()
    memory = np.arange(WalkingMemory.size, dtype=float)
    context.SetDiscreteState(1, memory)
    assert context.get_discrete_state(1).size() == WalkingMemory.size
    np.testing.assert_array_equal(controller.tracked_command(context), [22, 23, 24, 25])
    plan = controller.swing_plan(context)
    assert plan["step"] == 1 and plan["speed_integral"] == 9.0
    np.testing.assert_array_equal(plan["lift_off"], [2, 3, 4])
    np.testing.assert_array_equal(plan["footstep"], [5, 6, 7])
