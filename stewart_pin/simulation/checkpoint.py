"""Checkpoints of a long run, as data only, so that an interrupted run resumes where it was.

A run with a results directory writes ``checkpoint.npz`` there every ``checkpoint_interval``
simulated seconds (rounded to the simulator's blocks of 2000 integration steps; 0: never),
when it is stopped by a signal (at the block boundary where it stops), and once more just
before it closes, all atomically (temporary file, fsync, rename), so that the last checkpoint
is always whole and a kill at any instant of the closing leaves a directory that resumes. The
checkpoint holds everything the loop carries from one step to the next:

* the step index and the number of samples written (the series file is cut back to it);
* the platform's pose, twist and hydraulic state, the held valve command, the RK4
  extrapolation memory of the mechanism terms, the last loop-closure residual;
* what the residual split needs of the last controller sample (``given``: the platform pose
  and leg lengths of the reference the controller got, the ship pose it was built from; None
  before the first sample), so that the split series resume bit for bit also when a block
  does not end on a controller sample; and the estimator's confidence gains at that sample
  (``estimator_confidence``, six in [0, 1]; ones without an estimator's gate), for the series
  of that name (format 5: format 4 had neither the field nor the series);
* the controller's state as named arrays (its ``get_state()``; ``set_state()`` restores it);
* the supervisor's and the fault injector's ``get_state()``, serialised generically;
* the payload in effect, the events so far, the run spec (TOML) and the wall time spent.

**Format** (version :data:`FORMAT`): a NumPy ``.npz`` archive (a zip of ``.npy`` arrays)
whose member ``manifest`` is UTF-8 JSON (``{"format": "stewart-pin checkpoint", "version":
5, "state": ...}``) and whose other members are the arrays the manifest points to. Values are
encoded as JSON (``null``, booleans, numbers, strings) or as one-key objects: ``{"array":
name}`` (an array member), ``{"scalar": name}`` (a NumPy scalar), ``{"list": [...]}``,
``{"tuple": [...]}``, ``{"set": [...]}``, ``{"dict": [[key, value], ...]}``, and three value
types of the library: ``{"se3": [rotation, translation]}``, ``{"motion": vector}``,
``{"ship_state": [pose, twist, acceleration]}``. Arrays hold booleans, integers or floats
only; the archive is read with ``allow_pickle=False``. **Nothing in a checkpoint is ever
executed**: a pickled checkpoint (``checkpoint.pkl`` of earlier versions, or a pickle renamed)
is refused unread, with the reason.

**Validation on load**, before anything is changed in memory or on disk
(:func:`validate_checkpoint`): every field's name, type, shape, dtype and finiteness; the
rotation orthonormal; the step on a block boundary within the run; the sample count the one
the step implies; the spec equal to the directory's; the controller's arrays against its
state schema; the supervisor's and the injector's states against the structure of a freshly
built one's; then (:func:`~.results.check_series_for_resume`) the series on disk: long enough,
time finite, strictly increasing and ending where the checkpoint says. Any failure is a
:class:`CheckpointError` (a :class:`~stewart_pin.errors.ResultsError`) naming the field.

Resuming (:meth:`Simulator.resume <stewart_pin.simulation.simulator.Simulator.resume>`,
``stewart-pin simulate --resume DIR``) rebuilds the simulator from the directory's
``run.toml``, restores that state, cuts the series back to the checkpoint and integrates on;
the series is then the same, bit for bit, as an uninterrupted run's (the ship motion is a
function of time, the sensor noise is keyed by the sample instant, and the blocks of steps fall
at the same instants).
"""

from __future__ import annotations

import io
import json
import math
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .._atomic import atomic_write_bytes
from ..errors import ResultsError, SimulationError
from ..states import ShipState

__all__ = [
    "CHECKPOINT",
    "LEGACY_CHECKPOINT",
    "CheckpointError",
    "CheckpointLayout",
    "encode",
    "decode",
    "write_checkpoint",
    "read_checkpoint",
    "validate_checkpoint",
]

CHECKPOINT = "checkpoint.npz"
LEGACY_CHECKPOINT = "checkpoint.pkl"
FORMAT = 5
_MAGIC = "stewart-pin checkpoint"
_MAX_MEMBER = 1 << 30
"""Largest uncompressed archive member accepted [bytes] (a checkpoint is kilobytes)."""
_KINDS = "biuf"


class CheckpointError(ResultsError):
    """A checkpoint is missing, foreign, corrupt or inconsistent with its run."""


# ---------------------------------------------------------------------- generic codec
class _Encoder:
    def __init__(self) -> None:
        self.arrays: dict[str, np.ndarray] = {}

    def _array(self, value: np.ndarray, where: str) -> str:
        if value.dtype.kind not in _KINDS:
            raise SimulationError(
                f"cannot checkpoint {where}: an array of dtype {value.dtype} (booleans, "
                "integers and floats only)"
            )
        name = f"a{len(self.arrays)}"
        self.arrays[name] = np.array(value, order="C", copy=True)  # (0-d stays 0-d)
        return name

    def __call__(self, value: Any, where: str) -> Any:
        if isinstance(value, np.generic):  # (before float: np.float64 is a float)
            return {"scalar": self._array(np.asarray(value), where)}
        if value is None or isinstance(value, (bool, str)):
            return value
        if isinstance(value, int):
            return value
        if isinstance(value, float):
            return value
        if isinstance(value, np.ndarray):
            return {"array": self._array(value, where)}
        if isinstance(value, list):
            return {"list": [self(v, f"{where}[{i}]") for i, v in enumerate(value)]}
        if isinstance(value, tuple):
            return {"tuple": [self(v, f"{where}[{i}]") for i, v in enumerate(value)]}
        if isinstance(value, (set, frozenset)):
            items = sorted(value, key=repr)
            return {"set": [self(v, f"{where}{{}}") for v in items]}
        if isinstance(value, Mapping):
            return {
                "dict": [[self(k, f"{where} key"), self(v, f"{where}.{k}")] for k, v in
                         value.items()]
            }  # fmt: skip
        if isinstance(value, pin.SE3):
            return {"se3": [self(value.rotation.copy(), where),
                            self(value.translation.copy(), where)]}  # fmt: skip
        if isinstance(value, pin.Motion):
            return {"motion": self(value.vector.copy(), where)}
        if isinstance(value, ShipState):
            return {
                "ship_state": [
                    self(value.pose_ship_in_world, where),
                    self(value.twist_ship_in_ship, where),
                    self(value.acceleration_ship_in_ship, where),
                ]
            }
        raise SimulationError(
            f"cannot checkpoint {where}: a {type(value).__name__} is not plain data (give "
            "plain values, arrays, lists and dicts, or set checkpoint_interval = 0)"
        )


def encode(value: Any, where: str = "state") -> tuple[Any, dict[str, np.ndarray]]:
    """``(manifest node, arrays)`` of a value made of plain data (see the module docstring).

    Raises:
        SimulationError: a value that is not plain data (named by its path).
    """
    encoder = _Encoder()
    return encoder(value, where), encoder.arrays


def _array_of(node: Any, arrays: Mapping[str, np.ndarray], where: str) -> np.ndarray:
    if not isinstance(node, str) or node not in arrays:
        raise CheckpointError(f"checkpoint field {where}: refers to a missing array {node!r:.40}")
    array = arrays[node]
    if array.dtype.kind not in _KINDS:
        raise CheckpointError(
            f"checkpoint field {where}: an array of dtype {array.dtype} (booleans, integers "
            "and floats only)"
        )
    return array


def decode(node: Any, arrays: Mapping[str, np.ndarray], where: str = "state") -> Any:
    """The value :func:`encode` encoded (arrays are copies); :class:`CheckpointError` on
    anything else."""
    if node is None or isinstance(node, (bool, int, float, str)):
        return node
    if isinstance(node, list) or not isinstance(node, dict) or len(node) != 1:
        raise CheckpointError(f"checkpoint field {where}: not an encoded value: {node!r:.80}")
    (kind, body), = node.items()  # fmt: skip
    if kind == "array":
        return np.array(_array_of(body, arrays, where), copy=True)
    if kind == "scalar":
        array = _array_of(body, arrays, where)
        if array.shape != ():
            raise CheckpointError(f"checkpoint field {where}: a scalar of shape {array.shape}")
        return array[()]
    if kind in ("list", "tuple", "set", "dict", "se3", "ship_state") and not isinstance(
        body, list
    ):
        raise CheckpointError(f"checkpoint field {where}: {kind} is not a JSON list")
    if kind == "list":
        return [decode(v, arrays, f"{where}[{i}]") for i, v in enumerate(body)]
    if kind == "tuple":
        return tuple(decode(v, arrays, f"{where}[{i}]") for i, v in enumerate(body))
    if kind == "set":
        try:
            return {decode(v, arrays, f"{where}{{}}") for v in body}
        except TypeError:
            raise CheckpointError(f"checkpoint field {where}: a set of unhashable values") from None
    if kind == "dict":
        out = {}
        for item in body:
            if not isinstance(item, list) or len(item) != 2:
                raise CheckpointError(f"checkpoint field {where}: a dict item is not a pair")
            key = decode(item[0], arrays, f"{where} key")
            try:
                out[key] = decode(item[1], arrays, f"{where}.{key}")
            except TypeError:
                raise CheckpointError(f"checkpoint field {where}: an unhashable key") from None
        return out
    if kind == "se3":
        if len(body) != 2:
            raise CheckpointError(f"checkpoint field {where}: an SE3 is (rotation, translation)")
        rotation = _float_array(decode(body[0], arrays, where), (3, 3), where)
        translation = _float_array(decode(body[1], arrays, where), (3,), where)
        _check_rotation(rotation, where)
        return pin.SE3(rotation, translation)
    if kind == "motion":
        return pin.Motion(_float_array(decode(body, arrays, where), (6,), where))
    if kind == "ship_state":
        if len(body) != 3:
            raise CheckpointError(f"checkpoint field {where}: a ship state has three parts")
        pose, twist, acceleration = (decode(v, arrays, where) for v in body)
        if not (
            isinstance(pose, pin.SE3)
            and isinstance(twist, pin.Motion)
            and isinstance(acceleration, pin.Motion)
        ):
            raise CheckpointError(f"checkpoint field {where}: a malformed ship state")
        try:
            return ShipState(pose, twist, acceleration)
        except Exception as error:  # noqa: BLE001 - a non-finite ship state
            raise CheckpointError(f"checkpoint field {where}: {error}") from None
    raise CheckpointError(f"checkpoint field {where}: unknown value kind {kind!r:.40}")


def _float_array(value: Any, shape: tuple[int, ...], where: str, finite: bool = True):
    if not isinstance(value, np.ndarray):
        raise CheckpointError(
            f"checkpoint field {where}: expected a float64 array {shape}, got "
            f"{type(value).__name__}"
        )
    if value.dtype != np.float64:
        raise CheckpointError(f"checkpoint field {where}: expected float64, got {value.dtype}")
    if value.shape != shape:
        raise CheckpointError(
            f"checkpoint field {where}: expected shape {shape}, got {value.shape}"
        )
    if finite and not np.isfinite(value).all():
        raise CheckpointError(f"checkpoint field {where}: holds a non-finite value")
    return value


def _check_rotation(rotation: np.ndarray, where: str) -> None:
    error = float(np.abs(rotation.T @ rotation - np.eye(3)).max())
    if not error < 1e-9 or not np.linalg.det(rotation) > 0.0:
        raise CheckpointError(
            f"checkpoint field {where}: not a rotation matrix (|R^T R - 1| = {error:.3g})"
        )


# ---------------------------------------------------------------------- file
def write_checkpoint(directory: str | Path, state: dict[str, Any]) -> Path:
    """Write ``state`` (plain data) to ``directory/checkpoint.npz`` atomically.

    Raises:
        SimulationError: a value that is not plain data.
        OSError: the file could not be written (the previous checkpoint is intact).
    """
    node, arrays = encode(state)
    manifest = json.dumps({"format": _MAGIC, "version": FORMAT, "state": node})
    buffer = io.BytesIO()
    np.savez(buffer, manifest=np.frombuffer(manifest.encode("utf-8"), dtype=np.uint8), **arrays)
    return atomic_write_bytes(Path(directory) / CHECKPOINT, buffer.getvalue())


def read_checkpoint(directory: str | Path) -> dict[str, Any]:
    """The decoded state of a directory's checkpoint (not yet checked against its run: see
    :func:`validate_checkpoint`).

    Raises:
        CheckpointError: none, a pickled one (refused unread), or a corrupt or foreign file.
    """
    directory = Path(directory)
    path = directory / CHECKPOINT
    if not path.exists():
        legacy = directory / LEGACY_CHECKPOINT
        if legacy.exists():
            raise CheckpointError(
                f"{legacy} is a pickled checkpoint of an earlier stewart-pin: refused unread "
                "(loading a pickle can run any code); checkpoints are now data only "
                f"({CHECKPOINT}): rerun the run, or finish it with the version that wrote it"
            )
        raise CheckpointError(
            f"{path} is missing: the run wrote no checkpoint (checkpoint_interval = 0, or it "
            "stopped before the first one), so it cannot be resumed"
        )
    try:
        with open(path, "rb") as handle:
            head = handle.read(4)
    except OSError as error:
        raise CheckpointError(f"cannot read {path}: {error.strerror or error}") from None
    if head[:1] == b"\x80":
        raise CheckpointError(
            f"{path} is a Python pickle, not a data-only checkpoint: refused unread (loading a "
            "pickle can run any code)"
        )
    if head != b"PK\x03\x04":
        raise CheckpointError(f"{path} is corrupt: not a checkpoint archive (.npz)")
    try:
        with zipfile.ZipFile(path) as archive:
            for info in archive.infolist():
                if info.file_size > _MAX_MEMBER:
                    raise CheckpointError(
                        f"{path}: member {info.filename} of {info.file_size} bytes is too large"
                    )
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
    except CheckpointError:
        raise
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, KeyError, RuntimeError) as error:
        raise CheckpointError(f"{path} is corrupt: {error}") from None
    raw = arrays.pop("manifest", None)
    if raw is None or raw.dtype != np.uint8 or raw.ndim != 1:
        raise CheckpointError(f"{path} is corrupt: no manifest")
    try:
        manifest = json.loads(raw.tobytes().decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as error:
        raise CheckpointError(f"{path} is corrupt: its manifest is not JSON ({error})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != _MAGIC:
        raise CheckpointError(f"{path}: not a stewart-pin checkpoint")
    if manifest.get("version") != FORMAT:
        raise CheckpointError(
            f"{path}: checkpoint format {manifest.get('version')!r}, this version reads "
            f"{FORMAT} only: finish the run with the stewart-pin version that wrote it, or "
            "run it again from the start"
        )
    try:
        state = decode(manifest.get("state"), arrays)
    except RecursionError:
        raise CheckpointError(f"{path} is corrupt: nested too deeply") from None
    if not isinstance(state, dict):
        raise CheckpointError(f"{path}: the checkpoint's state is not a mapping")
    return state


# ---------------------------------------------------------------------- validation
@dataclass(frozen=True)
class CheckpointLayout:
    """What a checkpoint of one run must look like (from the simulator built for it).

    Attributes:
        spec_toml: The run spec (TOML) the checkpoint must carry.
        n_steps: Integration steps of the whole run.
        block: Steps per block (a checkpoint falls on a block boundary or at the end).
        output_every: Steps per output sample.
        step: Integration step [s].
        hyd_size: Length of the hydraulic state.
        mech_size: Length of the mechanism-term memory.
        mechanism_steps: Steps between evaluations of the mechanism terms.
    """

    spec_toml: str
    n_steps: int
    block: int
    output_every: int
    step: float
    hyd_size: int
    mech_size: int
    mechanism_steps: int

    def samples_at(self, step: int) -> int:
        """The samples a run has written before ``step`` (one every ``output_every`` steps)."""
        return -(-step // self.output_every)

    def time_of_sample(self, index: int) -> float:
        """The simulated time of output sample ``index`` [s], as the loop computes it."""
        return float(np.float64(index * self.output_every) * self.step)


_FIELDS = (
    "spec", "step", "samples", "rotation", "translation", "xi", "hyd", "u", "u_valve",
    "mechanism", "since_evaluation", "last_loop_residual", "given", "estimator_confidence",
    "controller", "supervisor", "faults", "sensor_unit", "estimator", "payload", "events",
    "wall_time",
)  # fmt: skip

_GIVEN = {
    "rotation_platform_to_ship": (3, 3),
    "translation_platform_in_ship": (3,),
    "leg_lengths": (6,),
    "rotation_ship_to_world": (3, 3),
    "translation_ship_in_world": (3,),
}
"""The fields of the checkpoint's ``given`` (see the module docstring) and their shapes."""


def _check_given(value: Any) -> None:
    if value is None:
        return
    if not isinstance(value, dict) or set(value) != set(_GIVEN):
        raise CheckpointError(
            f"checkpoint field given: expected None or the named arrays {sorted(_GIVEN)}"
        )
    for name, shape in _GIVEN.items():
        array = _float_array(value[name], shape, f"given.{name}")
        if name.startswith("rotation"):
            _check_rotation(array, f"given.{name}")


def _integer(state: dict, name: str, lo: int, hi: int) -> int:
    value = state[name]
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise CheckpointError(f"checkpoint field {name}: expected an integer, got {value!r:.40}")
    if not lo <= int(value) <= hi:
        raise CheckpointError(f"checkpoint field {name}: {value} is outside [{lo}, {hi}]")
    return int(value)


def _number(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise CheckpointError(f"checkpoint field {name}: expected a number, got {value!r:.40}")
    if not math.isfinite(float(value)):
        raise CheckpointError(f"checkpoint field {name}: {value} is not finite")
    return float(value)


def _same_structure(template: Any, value: Any, where: str, owner: type | None = None) -> None:
    """``value`` has ``template``'s structure: the same keys, types and array shapes (a None
    in the template admits any plain value: an optional field not yet set). At the top level
    (``owner`` the class whose state it is) every name of the template must be there; a name
    the fresh state lacks (a private attribute set later in a run: ``_`` and an identifier)
    is admitted as plain data unless it names something of the class (a method a state must
    never replace)."""
    if template is None or value is None:
        if value is not None:  # no template to compare with: plain data at least
            _plain(value, where)
        return
    numbers = (int, float, np.integer, np.floating)
    if isinstance(template, np.ndarray):
        if not isinstance(value, np.ndarray):
            raise CheckpointError(f"checkpoint field {where}: expected an array")
        if value.shape != template.shape or value.dtype != template.dtype:
            raise CheckpointError(
                f"checkpoint field {where}: expected {template.dtype} {template.shape}, got "
                f"{value.dtype} {value.shape}"
            )
        return
    if isinstance(template, bool) or isinstance(value, bool):
        if not isinstance(value, (bool, np.bool_)) or not isinstance(template, (bool, np.bool_)):
            raise CheckpointError(f"checkpoint field {where}: expected a boolean")
        return
    if isinstance(template, numbers):
        if not isinstance(value, numbers):
            raise CheckpointError(
                f"checkpoint field {where}: expected a number, got {type(value).__name__}"
            )
        return
    if isinstance(template, Mapping):
        if not isinstance(value, Mapping):
            raise CheckpointError(f"checkpoint field {where}: expected a mapping")
        if owner is not None:
            missing = sorted(map(str, set(template) - set(value)))
            if missing:
                raise CheckpointError(f"checkpoint field {where}: missing {missing}")
            for key in set(value) - set(template):
                if (
                    not isinstance(key, str)
                    or not key.startswith("_")
                    or not key.isidentifier()
                    or hasattr(owner, key)
                ):
                    raise CheckpointError(
                        f"checkpoint field {where}: unknown name {key!r:.60}"
                    )
                _plain(value[key], f"{where}.{key}")
        for key in set(template) & set(value):
            _same_structure(template[key], value[key], f"{where}.{key}")
        return
    if isinstance(template, (list, tuple)):
        if type(value) is not type(template):
            raise CheckpointError(
                f"checkpoint field {where}: expected a {type(template).__name__}, got "
                f"{type(value).__name__}"
            )
        if isinstance(template, tuple) and len(template) == len(value):
            for i, (a, b) in enumerate(zip(template, value, strict=True)):
                _same_structure(a, b, f"{where}[{i}]")
        return
    if type(value) is not type(template):
        raise CheckpointError(
            f"checkpoint field {where}: expected a {type(template).__name__}, got "
            f"{type(value).__name__}"
        )


def _plain(value: Any, where: str) -> None:
    """A value with no template to compare with: plain numbers, strings, None, and float64,
    int64 or bool arrays, in tuples, lists and dicts."""
    if isinstance(value, np.ndarray):
        if value.dtype not in (np.float64, np.int64, np.bool_):
            raise CheckpointError(f"checkpoint field {where}: an array of dtype {value.dtype}")
    elif isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            _plain(item, f"{where}[{i}]")
    elif isinstance(value, Mapping):
        for key, item in value.items():
            _plain(item, f"{where}.{key}")
    elif isinstance(value, np.generic) and value.dtype not in (np.float64, np.int64, np.bool_):
        raise CheckpointError(f"checkpoint field {where}: a scalar of dtype {value.dtype}")


def validate_checkpoint(
    state: dict[str, Any],
    layout: CheckpointLayout,
    controller: Any = None,
    supervisor: Any = None,
    faults: Any = None,
    estimator: Any = None,
) -> None:
    """Check a decoded checkpoint against its run (see the module docstring); changes nothing.

    Args:
        state: :func:`read_checkpoint`'s result.
        layout: The run's expected layout.
        controller: The controller to be restored (its ``state_schema()``, when it has one,
            checks the controller's arrays).
        supervisor: The freshly built supervisor (None: none); its ``get_state()`` is the
            structure the checkpoint's must have.
        faults: The freshly built fault injector (None: none), likewise.
        estimator: The run's ship-motion estimator (None: none, a perfect sensor); the
            checkpoint's ``estimator`` must be present exactly when it is. Its arrays and the
            sensor unit's (``sensor_unit``) are checked here as named numeric arrays, and by
            their owners' ``set_state`` when restored.

    Raises:
        CheckpointError: the first field that is wrong, named.
    """
    missing = [name for name in _FIELDS if name not in state]
    unknown = sorted(str(name) for name in state if name not in _FIELDS)
    if missing or unknown:
        raise CheckpointError(
            f"checkpoint fields differ from format {FORMAT}'s: missing {missing}, unknown "
            f"{unknown}"
        )
    if state["spec"] != layout.spec_toml:
        raise CheckpointError(
            "the checkpoint belongs to another run spec than this one (resume with the "
            "directory's own run.toml)"
        )
    step = _integer(state, "step", 0, layout.n_steps)
    if step % layout.block and step != layout.n_steps:
        raise CheckpointError(
            f"checkpoint field step: {step} is not on a block boundary ({layout.block} steps)"
        )
    samples = _integer(state, "samples", 0, layout.samples_at(layout.n_steps))
    if samples != layout.samples_at(step):
        raise CheckpointError(
            f"checkpoint field samples: {samples}, but step {step} has written "
            f"{layout.samples_at(step)} samples"
        )
    rotation = _float_array(state["rotation"], (3, 3), "rotation")
    _check_rotation(rotation, "rotation")
    _float_array(state["translation"], (3,), "translation")
    for name, size in (("xi", 6), ("hyd", layout.hyd_size), ("u", 6), ("u_valve", 6),
                       ("mechanism", layout.mech_size)):  # fmt: skip
        _float_array(state[name], (size,), name)
    _integer(state, "since_evaluation", 0, layout.mechanism_steps)
    residual = state["last_loop_residual"]
    if residual is not None and not _number(residual, "last_loop_residual") >= 0.0:
        raise CheckpointError("checkpoint field last_loop_residual: negative")
    _check_given(state["given"])
    gains = _float_array(state["estimator_confidence"], (6,), "estimator_confidence")
    if not np.all((gains >= 0.0) & (gains <= 1.0)):
        raise CheckpointError("checkpoint field estimator_confidence: a gain outside [0, 1]")
    if not _number(state["wall_time"], "wall_time") >= 0.0:
        raise CheckpointError("checkpoint field wall_time: negative")
    _check_controller(state["controller"], controller)
    for name, part in (("supervisor", supervisor), ("faults", faults)):
        value = state[name]
        if (value is None) != (part is None):
            raise CheckpointError(
                f"checkpoint field {name}: {'absent' if value is None else 'present'} in the "
                f"checkpoint, {'absent' if part is None else 'present'} in the run spec"
            )
        if value is not None:
            if not isinstance(value, dict):
                raise CheckpointError(f"checkpoint field {name}: expected a mapping")
            _same_structure(part.get_state(), value, name, type(part))
    if (state["estimator"] is None) != (estimator is None):
        raise CheckpointError(
            f"checkpoint field estimator: {'absent' if state['estimator'] is None else 'present'}"
            f" in the checkpoint, {'absent' if estimator is None else 'present'} in the run spec"
        )
    for name in ("sensor_unit", "estimator"):
        if state[name] is not None:
            _check_named_arrays(state[name], name)
    if not isinstance(state["payload"], dict):
        raise CheckpointError("checkpoint field payload: expected a mapping")
    _check_events(state["events"], step * layout.step)


def _check_named_arrays(value: Any, name: str) -> None:
    """A mapping of names to numeric arrays (their values are the owner's ``set_state``'s to
    check: an estimator's times may be infinite by design)."""
    if not isinstance(value, dict) or not all(
        isinstance(k, str) and isinstance(v, np.ndarray) for k, v in value.items()
    ):
        raise CheckpointError(f"checkpoint field {name}: expected named arrays")
    for key, array in value.items():
        if array.dtype.kind not in "fiub":
            raise CheckpointError(f"checkpoint field {name}.{key}: not a numeric array")


def _check_controller(value: Any, controller: Any) -> None:
    if not isinstance(value, dict) or not all(
        isinstance(k, str) and isinstance(v, np.ndarray) for k, v in value.items()
    ):
        raise CheckpointError("checkpoint field controller: expected named arrays")
    schema = getattr(controller, "state_schema", None)
    if schema is None:
        return
    fields = schema()  # name -> (shape, dtype): the controller's own description of its state
    if set(fields) != set(value):
        raise CheckpointError(
            f"checkpoint field controller: names differ (missing "
            f"{sorted(set(fields) - set(value))}, unknown {sorted(set(value) - set(fields))})"
        )
    for name, field in fields.items():
        array = value[name]
        if array.dtype != field.dtype or array.shape != tuple(field.shape):
            raise CheckpointError(
                f"checkpoint field controller.{name}: expected {field.dtype} {field.shape}, "
                f"got {array.dtype} {array.shape}"
            )
        if array.dtype.kind == "f" and not np.isfinite(array).all():
            raise CheckpointError(f"checkpoint field controller.{name}: holds a non-finite value")


def _check_events(events: Any, time_now: float) -> None:
    if not isinstance(events, list):
        raise CheckpointError("checkpoint field events: expected a list")
    for i, event in enumerate(events):
        if not isinstance(event, dict) or not all(isinstance(k, str) for k in event):
            raise CheckpointError(f"checkpoint field events[{i}]: expected a mapping")
        if not isinstance(event.get("kind"), str):
            raise CheckpointError(f"checkpoint field events[{i}].kind: expected a string")
        t = _number(event.get("time"), f"events[{i}].time")
        if t > time_now + 1e-9:
            raise CheckpointError(
                f"checkpoint field events[{i}].time: {t} s is after the checkpoint ({time_now} s)"
            )
