"""The notebooks run top to bottom in a fresh ``python3`` kernel, in the fast setting, and are
committed with their outputs stripped.

``STEWART_PIN_FAST=1`` (set here for the kernel) shortens every simulation to a few seconds of
simulated time and skips the live meshcat server, so the three notebooks run in about a minute.
"""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

NOTEBOOKS_DIR = Path(__file__).resolve().parents[1] / "notebooks"
NOTEBOOKS = sorted(NOTEBOOKS_DIR.glob("*.ipynb"))
CELL_TIMEOUT = 300


def test_there_are_the_four_notebooks():
    names = [p.name for p in NOTEBOOKS]
    assert names == [
        "01_model_validation.ipynb",
        "02_paper_results.ipynb",
        "03_browser_view.ipynb",
        "04_campaign.ipynb",
    ]


def _stripped_problems(nb) -> list[str]:
    problems = []
    for index, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        if cell.get("outputs"):
            problems.append(f"cell {index} has outputs")
        if cell.get("execution_count") is not None:
            problems.append(f"cell {index} has an execution count")
    return problems


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_committed_stripped(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    assert _stripped_problems(nb) == [], f"strip the outputs of {path.name}"
    repo = NOTEBOOKS_DIR.parent
    relative = path.relative_to(repo).as_posix()
    try:
        shown = subprocess.run(
            ["git", "show", f"HEAD:{relative}"], cwd=repo, capture_output=True, text=True
        )
    except FileNotFoundError:
        pytest.skip("git not available")
    if shown.returncode != 0:
        pytest.skip(f"{relative} is not committed yet")
    committed = nbformat.reads(shown.stdout, as_version=4)
    assert _stripped_problems(committed) == [], f"the committed {relative} holds outputs"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_executes_in_the_fast_setting(path, monkeypatch, tmp_path):
    if path.stem == "03_browser_view":
        from stewart_pin.viz import meshcat_available

        if not meshcat_available():
            pytest.skip("the browser-view tour needs the viz extra (meshcat)")
    monkeypatch.setenv("STEWART_PIN_FAST", "1")
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        nb,
        timeout=CELL_TIMEOUT,
        kernel_name="python3",
        resources={"metadata": {"path": str(tmp_path)}},
    )
    start = time.perf_counter()
    try:
        client.execute()
    except nbclient.exceptions.CellExecutionError as error:
        pytest.fail(f"{path.name}: a cell failed:\n{error}")
    elapsed = time.perf_counter() - start
    errors = [
        output
        for cell in nb.cells
        if cell.cell_type == "code"
        for output in cell.outputs
        if output.get("output_type") == "error"
    ]
    assert not errors, errors
    print(f"{path.name}: {elapsed:.1f} s")
    # the file on disk is left as it was (stripped)
    assert _stripped_problems(nbformat.read(path, as_version=4)) == []
    assert os.environ["STEWART_PIN_FAST"] == "1"
