"""The data-only checkpoint codec: what the supervisor and the injector hand over comes back
equal and of the same types; anything that is not plain data is refused; nothing unpickles."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from stewart_pin.errors import SimulationError
from stewart_pin.simulation.checkpoint import (
    CHECKPOINT,
    CheckpointError,
    decode,
    encode,
    read_checkpoint,
    write_checkpoint,
)
from stewart_pin.states import ShipState


def _equal(a, b) -> bool:
    if type(a) is not type(b):
        return False
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_equal(a[k], b[k]) for k in a)
    if isinstance(a, pin.SE3):
        return _equal(a.homogeneous, b.homogeneous)
    if isinstance(a, ShipState):
        return _equal(a.pose_ship_in_world, b.pose_ship_in_world) and _equal(
            a.twist_ship_in_ship.vector, b.twist_ship_in_ship.vector
        )
    if isinstance(a, float) and a != a:
        return b != b
    return a == b


STATE = {
    "mode": 2,
    "alpha": 0.1 + 0.2,  # a float whose digits matter
    "nan": float("nan"),
    "inf": -float("inf"),
    "flag": True,
    "none": None,
    "text": "reading holds NaN",
    "array": np.array([1.0, np.nan, 3.0]),
    "ints": np.arange(4, dtype=np.int64),
    "bools": np.array([True, False]),
    "scalar": np.float64(2.5),
    "zero_d": np.array(False),
    "tuple": (np.zeros(3), 4.0, ("nested", None)),
    "list": [1, [2.0, {"k": np.ones((2, 2))}]],
    "set": {0, 3, 1},
    "int_keys": {0: "a", 5: np.zeros(1)},
    "pose": pin.SE3(pin.utils.rpyToMatrix(0.1, -0.2, 0.3), np.array([1.0, 2.0, 3.0])),
    "ship": ShipState(
        pin.SE3(pin.utils.rpyToMatrix(0.05, 0.0, 0.0), np.zeros(3)),
        pin.Motion(np.arange(6.0)),
        pin.Motion(-np.arange(6.0)),
    ),
}


def test_plain_data_comes_back_equal_and_of_the_same_types(tmp_path):
    write_checkpoint(tmp_path, {"state": STATE})
    back = read_checkpoint(tmp_path)["state"]
    for key, value in STATE.items():
        assert _equal(value, back[key]), key


def test_arrays_come_back_as_copies():
    node, arrays = encode({"a": np.zeros(3)})
    out = decode(node, arrays)
    out["a"][0] = 1.0
    assert arrays[node["dict"][0][1]["array"]][0] == 0.0


@pytest.mark.parametrize("bad", [object(), np.array(["text"]), np.array([None]), b"bytes"])
def test_anything_but_plain_data_is_refused_when_writing(tmp_path, bad):
    with pytest.raises(SimulationError, match="cannot checkpoint state.field"):
        write_checkpoint(tmp_path, {"field": bad})
    assert not (tmp_path / CHECKPOINT).exists()


@pytest.mark.parametrize(
    "node",
    [{"exec": "os.system"}, {"array": "a9"}, {"se3": [1, 2]}, [1, 2], {"set": [{"list": []}]},
     {"dict": [["a"]]}, {"ship_state": [None, None, None]}],
)  # fmt: skip
def test_a_malformed_manifest_node_is_refused(node):
    with pytest.raises(CheckpointError):
        decode(node, {})


def test_a_rotation_that_is_not_one_is_refused():
    node, arrays = encode(pin.SE3.Identity())
    arrays[node["se3"][0]["array"]] = 2.0 * np.eye(3)
    with pytest.raises(CheckpointError, match="not a rotation"):
        decode(node, arrays)
