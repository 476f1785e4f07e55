"""Checkpoints of a long run, so that an interrupted run resumes where it was.

A run with a results directory and ``checkpoint_interval > 0`` writes ``checkpoint.pkl`` in the
directory every ``checkpoint_interval`` simulated seconds (rounded to the simulator's blocks of
2000 integration steps), atomically (temporary file, fsync, rename): the last complete
checkpoint is always readable. It holds everything the loop carries from one step to the next:

* the step index and the number of samples written (the series file is cut back to it);
* the platform's pose, twist and hydraulic state, the held valve command, the RK4
  extrapolation memory of the mechanism terms, the last loop-closure residual;
* the controller's internal state: ``controller.get_state()`` when it has one, otherwise its
  attributes except its models and parameters (which the spec rebuilds), pickled;
* the supervisor's and the fault injector's state, the payload in effect, the events so far;
* the run spec (TOML) it belongs to, and the wall time spent.

Resuming (:meth:`Simulator.resume <stewart_pin.simulation.simulator.Simulator.resume>`,
``stewart-pin simulate --resume DIR``) rebuilds the simulator from the directory's
``run.toml``, restores that state, cuts the series back to the checkpoint and integrates on;
the series is then the same, bit for bit, as an uninterrupted run's (the ship motion is a
function of time, the sensor noise is keyed by the sample instant, and the blocks of steps fall
at the same instants).

The file is a Python pickle: only resume directories you wrote yourself.
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import Any

from .._atomic import atomic_write_bytes
from ..errors import ResultsError, SimulationError

__all__ = ["CHECKPOINT", "controller_state", "restore_controller", "write_checkpoint",
           "read_checkpoint"]  # fmt: skip

CHECKPOINT = "checkpoint.pkl"
FORMAT = 2


def _is_configuration(value: Any) -> bool:
    """Models and parameters: rebuilt from the spec, not part of the controller's state."""
    from ..dynamics import StewartDynamics
    from ..hydraulics import DesignModel
    from ..model import StewartModel
    from ..params.base import Params

    return isinstance(value, (StewartDynamics, StewartModel, DesignModel, Params))


def controller_state(controller: Any) -> bytes:
    """The controller's internal state, pickled (see the module docstring)."""
    if hasattr(controller, "get_state") and hasattr(controller, "set_state"):
        payload: Any = ("get_state", controller.get_state())
    else:
        payload = ("attributes", {
            k: v for k, v in vars(controller).items() if not _is_configuration(v)
        })  # fmt: skip
    try:
        return pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as error:  # noqa: BLE001 - any pickling failure names the controller
        raise SimulationError(
            f"cannot checkpoint the controller {type(controller).__name__}: its state does not "
            f"pickle ({error}); give it get_state() / set_state(), or set checkpoint_interval = 0"
        ) from None


def restore_controller(controller: Any, blob: bytes) -> None:
    """Put a state from :func:`controller_state` back into a freshly built controller."""
    kind, state = pickle.loads(blob)
    if kind == "get_state":
        controller.set_state(state)
    else:
        vars(controller).update(state)


def write_checkpoint(directory: str | Path, state: dict[str, Any]) -> Path:
    """Write ``state`` to ``directory/checkpoint.pkl`` atomically."""
    data = pickle.dumps({"format": FORMAT, **state}, protocol=pickle.HIGHEST_PROTOCOL)
    return atomic_write_bytes(Path(directory) / CHECKPOINT, data)


def read_checkpoint(directory: str | Path) -> dict[str, Any]:
    """The last checkpoint of a results directory; :class:`ResultsError` if none is usable."""
    path = Path(directory) / CHECKPOINT
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ResultsError(
            f"{path} is missing: the run wrote no checkpoint (checkpoint_interval = 0, or it "
            "stopped before the first one), so it cannot be resumed"
        ) from None
    except OSError as error:
        raise ResultsError(f"cannot read {path}: {error}") from None
    try:
        state = pickle.loads(data)
    except Exception as error:  # noqa: BLE001 - corrupt or foreign file
        raise ResultsError(f"{path} is corrupt: {error}") from None
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise ResultsError(f"{path}: not a stewart-pin checkpoint of format {FORMAT}")
    return state
