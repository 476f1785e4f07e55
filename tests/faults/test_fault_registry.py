"""The fault registry: a fault type defined in this file, registered at run time, is read by
the run spec, acts through its hook in a run and is logged; malformed fault classes are
refused."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from stewart_pin.errors import ParameterError, PluginError
from stewart_pin.params.base import quantity
from stewart_pin.runner import run
from stewart_pin.simulation import RunSpec
from stewart_pin.simulation.faults import (
    FAULTS,
    CommandFault,
    Fault,
    LegFaultParams,
    register_fault,
)


@dataclass(frozen=True, eq=False)
class OffsetParams(LegFaultParams):
    offset: float = quantity(2.0, unit="mA", doc="added to the leg's command", min=-10.0, max=10.0)


class CommandOffset(CommandFault):
    """A constant offset on one leg's command (a biased D/A converter)."""

    type_name = "command_offset"
    Params = OffsetParams

    def command(self, t, u):
        u[self.leg] += self.params.offset


@pytest.fixture
def offset_fault():
    register_fault(CommandOffset)
    yield
    FAULTS.unregister("command_offset")


def _spec(faults):
    return RunSpec.from_dict({"duration": 0.5, "transient": 0.1, "controller": {"name": "pid"},
                              "faults": faults})  # fmt: skip


def test_a_fault_registered_at_run_time_acts_through_its_hook_and_is_logged(offset_fault):
    clean = run(_spec([]))
    faulty = run(_spec([{"type": "command_offset", "time": "0.2 s", "leg": 4, "offset": 3.0}]))
    assert faulty.events[0]["detail"] == "command_offset on leg 4 (offset = 3)"
    time = clean.series["time"]
    before, after = time < 0.2, time > 0.25
    shift = faulty.series["currents"] - clean.series["currents"]
    assert np.array_equal(shift[before], np.zeros_like(shift[before]))
    # the offset reaches the valve of leg 4 only at first; the PID then takes some of it back,
    # so the other legs' currents change by far less than the offset
    assert np.max(np.abs(shift[after, 3])) > 1.0
    others = np.delete(shift[after], 3, axis=1)
    assert np.max(np.abs(others)) < 0.5 * np.max(np.abs(shift[after, 3]))


def test_the_run_spec_reads_a_registered_fault_by_its_own_params(offset_fault):
    with pytest.raises(ParameterError) as info:
        _spec([{"type": "command_offset", "time": 1.0, "leg": 2, "offset": 20.0}])
    assert info.value.field == "faults[0].offset"
    with pytest.raises(ParameterError) as info:
        _spec([{"type": "command_offset", "time": 1.0}])
    assert info.value.field == "faults[0].leg"


def test_a_malformed_fault_class_is_refused():
    class NoHook(Fault):
        type_name = "no_hook"

    with pytest.raises(PluginError, match="exactly one of"):
        register_fault(NoHook)

    class Abstract(CommandFault):
        type_name = "abstract"

    with pytest.raises(PluginError, match="abstract"):
        register_fault(Abstract)

    class Misnamed(CommandOffset):
        type_name = "misnamed"

    with pytest.raises(PluginError, match="already registered"):
        FAULTS.register("valve_stuck", Misnamed)
    with pytest.raises(PluginError, match="type_name is 'misnamed'"):
        FAULTS.register("other", Misnamed)
