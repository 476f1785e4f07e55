"""Reopening an unfinished run's series (what a resume does first): a file that is not the
series this library writes is refused with the library's error, and the HDF5 file is closed
on every failure path (an open handle would keep the file busy for the next attempt)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import h5py
import pytest

from stewart_pin.errors import ResultsError
from stewart_pin.simulation import ResultsWriter, Simulator, ValvesClosed, paper_run_spec
from stewart_pin.simulation.checkpoint import CHECKPOINT
from stewart_pin.simulation.lock import LOCK_FILE
from stewart_pin.simulation.results import directory_state, load_results


def _open_files() -> int:
    return len(h5py.h5f.get_obj_ids(types=h5py.h5f.OBJ_FILE))


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A short run's directory; each test copies it and marks it unfinished."""
    spec = paper_run_spec("roll-sine", "pid", 0.3).replace(transient=0.1, output_rate=100.0)
    out = tmp_path_factory.mktemp("finished") / "run"
    Simulator(spec, ValvesClosed()).run(out)
    return out


def _unfinished(finished, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(finished, out)
    (out / "status.json").write_text(json.dumps({"status": "partial"}), encoding="utf-8")
    return out


def _contiguous(handle):
    data = handle["mode"][...]
    del handle["mode"]
    handle.create_dataset("mode", data=data)  # not chunked, fixed size


def _group(handle):
    del handle["mode"]
    handle.create_group("mode")


def _missing(handle):
    del handle["mode"]


@pytest.mark.parametrize("damage", [_contiguous, _group, _missing])
def test_a_series_file_of_the_wrong_make_is_refused_and_closed(finished, tmp_path, damage):
    out = _unfinished(finished, tmp_path)
    with h5py.File(out / "series.h5", "a") as handle:
        damage(handle)
    before = _open_files()
    with pytest.raises(ResultsError, match="mode"):
        ResultsWriter.reopen(out, 10)
    assert _open_files() == before
    assert not (out / LOCK_FILE).exists()


def test_a_write_that_fails_after_the_file_is_open_closes_it(finished, tmp_path):
    out = _unfinished(finished, tmp_path)
    (out / "metrics.json").unlink()
    (out / "metrics.json").mkdir()  # the stale metrics cannot be removed
    (out / "metrics.json" / "x").write_text("", encoding="utf-8")
    before = _open_files()
    with pytest.raises(ResultsError, match="metrics.json"):
        ResultsWriter.reopen(out, 10)
    assert _open_files() == before
    assert not (out / LOCK_FILE).exists()


def test_a_sound_file_reopens_cut_back_to_the_samples_asked(finished, tmp_path):
    out = _unfinished(finished, tmp_path)
    before = _open_files()
    writer = ResultsWriter.reopen(out, 10)
    try:
        assert writer.samples == 10
        assert all(len(values) == 10 for values in writer.read_series().values())
    finally:
        writer.abandon()
    assert _open_files() == before


def test_a_complete_run_whose_checkpoint_cannot_be_removed_stays_complete(tmp_path, monkeypatch):
    """The status says complete before the checkpoint goes; a checkpoint that cannot be
    removed (here: unlink refused) is a leftover to warn about, not a reason to mark the run
    partial: its series, metrics and events are all written."""
    spec = paper_run_spec("roll-sine", "pid", 0.4).replace(
        transient=0.1, output_rate=100.0, checkpoint_interval=0.1
    )
    out = tmp_path / "run"
    real_unlink = Path.unlink

    def refuse_checkpoint(path, *args, **kwargs):
        if path.name == CHECKPOINT:
            raise PermissionError(13, "Permission denied", str(path))
        return real_unlink(path, *args, **kwargs)

    monkeypatch.setattr(Path, "unlink", refuse_checkpoint)
    with pytest.warns(ResourceWarning, match="leftover"):
        Simulator(spec, ValvesClosed()).run(out)
    monkeypatch.undo()
    assert (out / CHECKPOINT).exists()
    assert directory_state(out)["state"] == "complete"
    assert load_results(out).status["status"] == "complete"
    assert not (out / LOCK_FILE).exists()


def test_a_series_file_from_before_the_confidence_series_loads_with_gains_of_one(
    finished, tmp_path
):
    """A run written before the estimator's confidence series existed (the dataset absent)
    still loads: that series reads as ones (no gate acted), every other as written."""
    from stewart_pin.simulation import load_results
    from stewart_pin.simulation.results import load_series

    out = tmp_path / "run"
    shutil.copytree(finished, out)
    whole = load_results(out)
    with h5py.File(out / "series.h5", "a") as handle:
        del handle["estimator_confidence"]
    old = load_results(out)
    n = whole.series["time"].shape[0]
    assert old.series["estimator_confidence"].shape == (n, 6)
    assert (old.series["estimator_confidence"] == 1.0).all()
    for name, values in whole.series.items():
        assert (old.series[name] == values).all(), name
    thinned = load_series(out, max_samples=10)
    assert thinned["estimator_confidence"].shape == thinned["time"].shape + (6,)
