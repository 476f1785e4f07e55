"""numba's cache of the kernels: an edit of any kernel file reaches every cached caller.

numba keys each cached function on its own file only: a cached kernel calling another file's
kernel kept the old callee after that file changed (the callee's result went from 2.0 to 101.0,
the cached caller's stayed at 4.0). :mod:`stewart_pin.kernel_cache` keys the whole cache on all
kernel sources. The tests run a real pair in fresh interpreters on a copy of the library: the
leg Jacobian (``legs_kernel``, stewart_pin/_kinematics_kernels.py) calls the shared cross
product (``cross``, stewart_pin/small_linalg.py).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import stewart_pin
from stewart_pin.kernel_cache import kernel_cache_directory, kernel_source_files

_PACKAGES = ("stewart_pin", "controllers")
_ENV = ("NUMBA_CACHE_DIR", "STEWART_PIN_NUMBA_CACHE_DIR")

_PROBE = """
import json, os
import numpy as np
import stewart_pin
from stewart_pin.kernel_cache import kernel_cache_directory
from stewart_pin.kinematics import legs_kernel
from stewart_pin.small_linalg import cross

angles = np.arange(6) * np.pi / 3
base = np.stack([np.cos(angles), np.sin(angles), np.zeros(6)], axis=1)
top = 0.5 * np.stack([np.cos(angles + 0.3), np.sin(angles + 0.3), np.zeros(6)], axis=1)
jac = legs_kernel(base, top, np.eye(3), np.array([0.0, 0.0, 1.0]), np.zeros(6))[4]
stats = legs_kernel.stats
print(json.dumps({
    "callee": cross(1.0, 0.0, 0.0, 0.0, 2.0, 0.0)[2],
    "caller": jac[:, 5].tolist(),
    "hits": sum(stats.cache_hits.values()),
    "misses": sum(stats.cache_misses.values()),
    "directory": str(kernel_cache_directory()),
    "cache_path": stats.cache_path,
}))
"""


def _copy_library(target: Path) -> Path:
    source_root = Path(stewart_pin.__file__).resolve().parent.parent
    for package in _PACKAGES:
        shutil.copytree(
            source_root / package,
            target / package,
            ignore=shutil.ignore_patterns("__pycache__", "*.h5", "*.png"),
        )
    return target


def _run(source: Path, env: dict[str, str]) -> dict:
    done = subprocess.run(
        [sys.executable, "-c", _PROBE],
        env={**env, "PYTHONPATH": str(source)},
        cwd=source,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.fixture
def library_copy(tmp_path):
    """A copy of the library, and an environment with no numba cache directory chosen and a
    user cache directory of its own."""
    source = _copy_library(tmp_path / "src")
    env = {k: v for k, v in os.environ.items() if k not in _ENV}
    env["XDG_CACHE_HOME"] = str(tmp_path / "user-cache")
    return source, env, tmp_path


def test_an_edit_of_a_callee_in_another_file_reaches_its_cached_caller(library_copy):
    source, env, tmp_path = library_copy
    first = _run(source, env)
    second = _run(source, env)
    # the cache is really used (or the test could not fail): compiled once, then loaded
    assert first["misses"] > 0
    assert (second["hits"], second["misses"]) == (first["misses"], 0)
    assert first["callee"] == second["callee"] == 2.0
    assert first["caller"] == second["caller"]
    assert Path(first["cache_path"]).is_relative_to(first["directory"])
    assert Path(first["directory"]).is_relative_to(tmp_path / "user-cache")
    assert not list(source.rglob("*.nbi"))  # nothing cached beside the sources

    callee = source / "stewart_pin" / "small_linalg.py"
    text = callee.read_text()
    edited = text.replace("a0 * b1 - a1 * b0\n", "a0 * b1 - a1 * b0 + 99.0\n", 1)
    assert edited != text
    callee.write_text(edited)
    # a child of a library process inherits the directory the library set: it recomputes it
    inherited = {**env, "NUMBA_CACHE_DIR": second["directory"],
                 "STEWART_PIN_NUMBA_CACHE_DIR": second["directory"]}  # fmt: skip
    third = _run(source, inherited)
    assert third["directory"] != second["directory"]
    assert third["callee"] == 101.0
    # the z component of each leg's r x n moved by the edit's 99 (rounding of 99 + |x| < 1)
    assert third["caller"] == pytest.approx([x + 99.0 for x in first["caller"]], abs=1e-13)
    assert third["misses"] > 0


def test_a_numba_cache_directory_the_user_chose_is_kept(library_copy, tmp_path):
    source, env, _ = library_copy
    chosen = tmp_path / "mine"
    done = subprocess.run(
        [sys.executable, "-c", "import os, stewart_pin\n"
         "from stewart_pin.kernel_cache import kernel_cache_directory\n"
         "print(os.environ['NUMBA_CACHE_DIR'], kernel_cache_directory())"],
        env={**env, "PYTHONPATH": str(source), "NUMBA_CACHE_DIR": str(chosen)},
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == [str(chosen), str(chosen)]


def test_every_file_that_defines_a_kernel_is_in_the_cache_key():
    root = Path(stewart_pin.__file__).resolve().parent.parent
    defining = {
        path.resolve()
        for package in _PACKAGES
        for path in (root / package).rglob("*.py")
        if re.search(r"@(numba\.)?(njit|jit|vectorize|cfunc)\b", path.read_text())
    }
    assert defining  # the library has kernels
    assert defining <= {p.resolve() for p in kernel_source_files()}


def test_this_process_caches_in_the_directory_of_this_version_of_the_kernels():
    directory = kernel_cache_directory()
    if os.environ.get("NUMBA_CACHE_DIR") != os.environ.get("STEWART_PIN_NUMBA_CACHE_DIR"):
        pytest.skip("NUMBA_CACHE_DIR chosen by the user")
    from stewart_pin.kinematics import legs_kernel

    assert Path(legs_kernel.stats.cache_path).is_relative_to(directory)


def test_a_controllers_kernel_module_imported_first_caches_in_the_library_directory(
    library_copy,
):
    """``controllers`` is a package of its own: importing one of its kernel modules before
    anything else still sets the cache directory before numba places the kernels."""
    source, env, _ = library_copy
    done = subprocess.run(
        [sys.executable, "-c", "import controllers._filters_kernels as m\n"
         "from stewart_pin.kernel_cache import kernel_cache_directory\n"
         "print(m.tracker_update.stats.cache_path, kernel_cache_directory())"],
        env={**env, "PYTHONPATH": str(source)},
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    cache_path, directory = done.stdout.split()
    assert Path(cache_path).is_relative_to(directory)


def test_the_key_follows_the_controllers_package_python_imports(library_copy):
    """A ``controllers`` folder beside ``stewart_pin`` that Python does not import (another
    copy comes first on the path) is not what runs: the key hashes the imported one's files,
    so an edit there makes a new key and an edit of the folder beside does not."""
    source, env, tmp_path = library_copy
    imported = tmp_path / "first"
    shutil.copytree(source / "controllers", imported / "controllers")
    probe = ("import json, controllers, stewart_pin.kernel_cache as k\n"
             "print(json.dumps({'files': [str(p) for p in k.kernel_source_files()],\n"
             "                  'key': k.kernel_cache_key(),\n"
             "                  'imported': controllers.__file__}))")  # fmt: skip
    path = os.pathsep.join([str(imported), str(source)])

    def key_files() -> dict:
        done = subprocess.run(
            [sys.executable, "-c", probe], capture_output=True, text=True,
            env={**env, "PYTHONPATH": path}, cwd=tmp_path, timeout=120,
        )  # fmt: skip
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout.strip().splitlines()[-1])

    first = key_files()
    assert Path(first["imported"]).is_relative_to(imported)
    controllers_files = [Path(f) for f in first["files"] if "controllers" in Path(f).parts]
    assert controllers_files  # the controllers' kernels are keyed ...
    assert all(f.is_relative_to(imported) for f in controllers_files)  # ... the imported ones
    kernel = next(f for f in controllers_files if f.name.endswith("_kernels.py"))
    beside = source / "controllers" / kernel.name
    beside.write_text(beside.read_text() + "\n# edited beside\n")
    assert key_files()["key"] == first["key"]
    kernel.write_text(kernel.read_text() + "\n# edited where it is imported from\n")
    assert key_files()["key"] != first["key"]
