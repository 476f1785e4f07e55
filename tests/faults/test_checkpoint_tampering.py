"""Tampered checkpoints (issue 17): a well-formed archive whose fields were changed is refused
with the library's error, naming the field, before anything is changed in memory or on disk;
the same simulator then resumes the genuine checkpoint bit for bit."""

from __future__ import annotations

import hashlib
import io
import json
import shutil
import uuid
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from integrity_helpers import assert_same_results, cli, one_line_error, run_spec

from stewart_pin.errors import ResultsError
from stewart_pin.runner import build_simulator
from stewart_pin.simulation.checkpoint import CHECKPOINT, read_checkpoint, write_checkpoint

# a sensor fault before the checkpoint, so the supervisor's and the injector's states matter
SPEC = run_spec(5.0, faults=({"type": "sensor_nan", "time": 1.0, "duration": 0.3},))


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    """(reference directory, a directory interrupted at 4.5 s with its checkpoint at 4 s, the
    simulator every refused resume goes through)."""
    root = tmp_path_factory.mktemp("tamper")
    build_simulator(SPEC).run(root / "whole", keep_series=False)

    def stop(t):
        if t >= 4.5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        build_simulator(SPEC).run(root / "cut", progress=stop)
    return root / "whole", root / "cut", build_simulator(SPEC), root


def _digest(directory: Path) -> dict[str, str]:
    return {
        p.name: hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(directory.iterdir())
        if p.is_file()
    }


def _raw(directory: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """The archive's manifest and arrays, as stored (no decoding, no checks)."""
    with np.load(directory / CHECKPOINT, allow_pickle=False) as archive:
        arrays = {name: archive[name] for name in archive.files}
    manifest = json.loads(arrays.pop("manifest").tobytes().decode("utf-8"))
    return manifest, arrays


def _write_raw(directory: Path, manifest: dict, arrays: dict[str, np.ndarray]) -> None:
    buffer = io.BytesIO()
    text = json.dumps(manifest).encode("utf-8")
    np.savez(buffer, manifest=np.frombuffer(text, dtype=np.uint8), **arrays)
    (directory / CHECKPOINT).write_bytes(buffer.getvalue())


def _fields(manifest: dict) -> list:
    """The [key, node] pairs of the state's top-level mapping (edited in place)."""
    return manifest["state"]["dict"]


def _node(manifest: dict, name: str):
    for item in _fields(manifest):
        if item[0] == name:
            return item
    raise KeyError(name)


def _copy(case) -> Path:
    _, cut, _, root = case
    out = root / uuid.uuid4().hex
    shutil.copytree(cut, out)
    return out


def _refused(case, directory: Path, match: str | None = None) -> str:
    """Resume ``directory`` with the shared simulator: refused, nothing on disk changed."""
    before = _digest(directory)
    with pytest.raises(ResultsError) as info:
        case[2].resume(directory)
    assert _digest(directory) == before
    if match is not None:
        assert match in str(info.value), str(info.value)
    return str(info.value)


# ---------------------------------------------------------------------- the probes
def test_hyd_of_the_wrong_shape_is_refused(case):
    out = _copy(case)
    state = read_checkpoint(out)
    state["hyd"] = np.resize(state["hyd"], 30)
    write_checkpoint(out, state)
    _refused(case, out, "hyd")


def test_samples_beyond_the_file_are_refused(case):
    out = _copy(case)
    state = read_checkpoint(out)
    state["samples"] += 150
    write_checkpoint(out, state)
    _refused(case, out, "samples")
    # fewer samples than the step has written: the resumed series would have a gap
    state["samples"] -= 160
    write_checkpoint(out, state)
    _refused(case, out, "samples")
    # a step and a sample count that agree, but beyond what the series file holds
    state["step"], state["samples"] = 5000, 500
    write_checkpoint(out, state)
    _refused(case, out, "does not belong")


def test_a_string_rotation_is_refused_on_the_command_line(case):
    out = _copy(case)
    manifest, arrays = _raw(out)
    name = _node(manifest, "rotation")[1]["array"]
    arrays[name] = np.array([["1", "0", "0"], ["0", "1", "0"], ["0", "0", "1"]])
    _write_raw(out, manifest, arrays)
    _refused(case, out, "rotation")
    process = cli("simulate", "--resume", str(out), "--no-plots", "--no-progress")
    _, err = process.communicate(timeout=120)
    assert process.returncode == 2, err
    assert "rotation" in one_line_error(err)


@pytest.mark.parametrize(
    "field, change",
    [
        ("rotation_platform_to_ship", lambda a: a * 1.01),  # not a rotation
        ("translation_platform_in_ship", lambda a: a * np.nan),
        ("leg_lengths", lambda a: a[:5]),
        ("rotation_ship_to_world", lambda a: a.astype(np.float32)),
    ],
)
def test_a_bad_given_reference_is_refused(case, field, change):
    """The reference the split reads after the checkpoint (``given``): each array checked
    (shape, dtype, finite, a rotation), the field named."""
    out = _copy(case)
    state = read_checkpoint(out)
    assert set(state["given"]) >= {field}
    state["given"][field] = change(state["given"][field])
    write_checkpoint(out, state)
    _refused(case, out, f"given.{field}")
    state["given"] = {"leg_lengths": np.zeros(6)}
    write_checkpoint(out, state)
    _refused(case, out, "given")


def test_a_series_whose_time_goes_back_is_refused(case):
    out = _copy(case)
    with h5py.File(out / "series.h5", "r+") as handle:  # (a partial run: promoted)
        time = handle["time"]
        time[100] = time[50]
    _refused(case, out, "time")


def test_a_rotation_that_is_not_one_is_refused(case):
    out = _copy(case)
    state = read_checkpoint(out)
    state["rotation"] = state["rotation"] * 1.01
    write_checkpoint(out, state)
    _refused(case, out, "rotation")


# ---------------------------------------------------------------------- the property
_GARBAGE = [
    "text",
    {"bogus": 1},
    {"array": "missing"},
    {"list": "x"},
    {"dict": [[1]]},
    {"se3": 3},
    {"scalar": "a0"},
]
_INTEGER_GARBAGE = [-1, 10**30, 1.5, True, None, 2001]
_FLOAT_GARBAGE = [-1.0, float("nan"), float("inf"), True]


def _array_corruptions(array: np.ndarray, finite: bool = True) -> list[np.ndarray]:
    """Wrong shapes and dtypes; non-finite values where the field must be finite (the
    supervisor's and the injector's arrays may hold NaN: a NaN reading is held there)."""
    out = [
        np.append(array.ravel(), 0.0),
        np.asarray(array, dtype=np.float32),
        np.full(array.shape, "x"),
        np.zeros(array.shape + (2,)),
    ]
    if array.dtype.kind != "f":
        out.append(np.zeros(array.shape))
    elif finite:
        out += [np.full(array.shape, np.nan), np.full(array.shape, -np.inf)]
    return out


def _corruptions(manifest: dict, arrays: dict, known: dict) -> list[tuple[str, object]]:
    """Every (field, corruption) that makes the checkpoint invalid: a corruption is a node to
    put in place of the field's, ("array", array) for its array, "delete", or "add".

    ``known``: the supervisor's and the injector's fields that a fresh state holds a value
    of (today's supervisor adds some fields during a run and starts others at None; those
    have no template to check a shape against, only their dtypes, so only the known ones
    get every corruption)."""
    out: list[tuple[str, object]] = []
    for name, node in _fields(manifest):
        out.append((name, "delete"))
        out += [(name, g) for g in _GARBAGE]
        if isinstance(node, dict) and "array" in node:
            out += [(name, ("array", a)) for a in _array_corruptions(arrays[node["array"]])]
        if name in ("step", "samples", "since_evaluation"):
            out += [(name, g) for g in _INTEGER_GARBAGE]
        if name in ("step", "samples"):  # one off: a gap or an overlap in the series
            out += [(name, node - 1), (name, node + 1)]
        if name in ("wall_time", "last_loop_residual"):
            out += [(name, g) for g in _FLOAT_GARBAGE]
        if name in ("supervisor", "faults"):
            out.append((name, None))
        if name in ("controller", "supervisor", "faults"):
            for key, value in node["dict"]:
                if name in known and key not in known[name]:
                    continue
                out.append((f"{name}.{key}", "delete"))
                if isinstance(value, dict) and "array" in value:
                    finite = name == "controller"
                    for bad in _array_corruptions(arrays[value["array"]], finite):
                        out.append((f"{name}.{key}", ("array", bad)))
            out.append((f"{name}.step", "add"))  # a name of a method (supervisor) / unknown
    out.append(("surplus", "add"))
    return out


def _apply(manifest: dict, arrays: dict, target: str, corruption) -> None:
    head, _, key = target.partition(".")
    items = _fields(manifest)
    if key:
        items = _node(manifest, head)[1]["dict"]
        head = key
    if corruption == "add":
        items.append([head, 0.0])
        return
    index = next(i for i, item in enumerate(items) if item[0] == head)
    if corruption == "delete":
        del items[index]
    elif isinstance(corruption, tuple) and corruption[0] == "array":
        arrays[items[index][1]["array"]] = corruption[1]
    else:
        items[index][1] = corruption


@pytest.fixture(scope="module")
def corruptions(case):
    fresh = build_simulator(SPEC)
    known = {
        name: {key for key, value in part.get_state().items() if value is not None}
        for name, part in (("supervisor", fresh.supervisor), ("faults", fresh.faults))
    }
    return _corruptions(*_raw(case[1]), known)


@settings(
    max_examples=50,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(data=st.data())
def test_any_one_corrupted_field_is_refused_and_changes_nothing(case, corruptions, data):
    target, corruption = data.draw(st.sampled_from(corruptions), label="corruption")
    out = _copy(case)
    manifest, arrays = _raw(out)
    _apply(manifest, arrays, target, corruption)
    _write_raw(out, manifest, arrays)
    _refused(case, out)
    shutil.rmtree(out)


def test_every_one_corrupted_field_is_refused_and_changes_nothing(case, corruptions):
    """The property's space, exhaustively (about 330 corruptions, a few seconds)."""
    for target, corruption in corruptions:
        out = _copy(case)
        manifest, arrays = _raw(out)
        _apply(manifest, arrays, target, corruption)
        _write_raw(out, manifest, arrays)
        try:
            _refused(case, out)
        except BaseException as failure:
            raise AssertionError(f"{target}: {corruption!r:.200}") from failure
        shutil.rmtree(out)


def test_after_every_refusal_the_same_simulator_resumes_bit_for_bit(case):
    """(Runs after the property: the refused checkpoints left the simulator untouched.)"""
    whole, _, simulator, _ = case
    out = _copy(case)
    result = simulator.resume(out)
    assert result.status == "complete"
    assert_same_results(whole, out)
