"""Where numba caches the library's compiled kernels: one directory per version of all of them.

numba's on-disk cache (``cache=True``) keys each function on its own source file only. A cached
kernel that calls a kernel of another file carries the callee's compiled code inside its own
cache entry, so after the callee's file changes the caller keeps running the old callee (numba
0.68: the callee's result went from 2.0 to 101.0, the cached caller's stayed at 4.0). The
library's kernels call one another across files (the shared small linear algebra, the legs in
the RK4 step, the projection in the controller's sample), so numba's own keying is not enough.

:func:`configure_kernel_cache` (run by ``import stewart_pin``, before any kernel module is
imported, so before numba picks a cache location for any kernel) points numba's cache directory
(``NUMBA_CACHE_DIR``, read by numba's ``UserProvidedCacheLocator`` when each ``@njit(cache=True)``
function is decorated) at ``<user cache>/stewart-pin/numba/<key>``, where the key hashes the
source of every kernel file of the library (every ``.py`` file of ``stewart_pin`` and of the
``controllers`` package Python imports, that imports numba), numba's and Python's versions and
the CPU. Any edit of any kernel file makes a new key, so every kernel is compiled afresh: a
stale callee cannot survive. ``<user cache>`` is ``$XDG_CACHE_HOME`` or ``~/.cache`` (a
per-user temporary directory when that is not writable).

The setting is process-wide (numba has one cache directory): numba functions of the user's
own code decorated after ``import stewart_pin`` cache under the same directory, each in a
subdirectory of its own source directory. It is also set in the environment, so child
processes (Dask workers, multiprocessing) inherit it; a child recomputes the key, since it may
run another copy of the library.

Compiling is also made cheaper: with ``colorama`` installed, numba colours the message of every
failed overload attempt while it types a kernel (tens of thousands per cold compile of the
library, about 1 s of CPU in all, measured with cProfile); :func:`configure_kernel_cache` sets
``NUMBA_DISABLE_ERROR_MESSAGE_HIGHLIGHTING`` (unless the user set it) before numba is imported,
so numba's error messages come uncoloured. It changes no compiled code.

A user who sets ``NUMBA_CACHE_DIR`` (or ``numba.config.CACHE_DIR`` before importing the library)
keeps control: the library then leaves numba's cache directory alone, and the caches in it are
the user's to clear after editing a kernel.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import importlib.util
import os
import platform
import re
import sys
import tempfile
import warnings
from pathlib import Path

__all__ = [
    "configure_kernel_cache",
    "kernel_cache_directory",
    "kernel_cache_key",
    "kernel_source_files",
]

_ENV = "NUMBA_CACHE_DIR"
_NO_HIGHLIGHTING = "NUMBA_DISABLE_ERROR_MESSAGE_HIGHLIGHTING"  # read by numba when imported
_OURS = "STEWART_PIN_NUMBA_CACHE_DIR"  # the value the library set (a parent's, when inherited)
_KEY_LENGTH = 20
_IMPORTS_NUMBA = re.compile(rb"^\s*(?:from|import)\s+numba\b", re.MULTILINE)

_configured: Path | None = None


def _package_directories() -> list[Path]:
    """The directories of the packages that hold the kernels: ``stewart_pin`` (this one) and
    the ``controllers`` package Python imports (found by the import system without importing
    it: the one imported already, or the first on ``sys.path``), wherever it lies; a
    ``controllers`` folder beside ``stewart_pin`` that Python would not import is not keyed."""
    here = Path(__file__).resolve().parent
    directories = [here]
    try:
        spec = importlib.util.find_spec("controllers")
    except (ImportError, ValueError):  # (a broken entry in sys.modules: nothing to key on)
        spec = None
    if spec is not None and spec.submodule_search_locations:
        directories.extend(Path(p).resolve() for p in spec.submodule_search_locations)
    return directories


def kernel_source_files() -> list[Path]:
    """Every source file of the library that imports numba (its compiled kernels), sorted."""
    files = []
    for directory in _package_directories():
        for path in sorted(directory.rglob("*.py")):
            if "__pycache__" in path.parts:
                continue
            if _IMPORTS_NUMBA.search(path.read_bytes()):
                files.append(path)
    return files


def kernel_cache_key() -> str:
    """A hex digest of every kernel source file (names and contents), the numba, llvmlite and
    Python versions and the host CPU's name."""
    digest = hashlib.sha256()
    for path in kernel_source_files():
        digest.update(f"{path.parent.name}/{path.name}\0".encode())
        digest.update(path.read_bytes())
        digest.update(b"\0")
    digest.update(_platform_description().encode())
    return digest.hexdigest()[:_KEY_LENGTH]


def _platform_description() -> str:
    try:
        numba_version = importlib.metadata.version("numba")
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover - numba is a dependency
        numba_version = "?"
    try:
        import llvmlite
        import llvmlite.binding

        llvm = f"llvmlite {llvmlite.__version__} {llvmlite.binding.get_host_cpu_name()}"
    except Exception:  # pragma: no cover - llvmlite comes with numba
        llvm = "llvmlite ?"
    return f"numba {numba_version}; {llvm}; {platform.machine()}; {sys.implementation.cache_tag}"


def _user_cache_root() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "stewart-pin" / "numba"


def _writable(directory: Path) -> bool:
    try:
        directory.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=directory).close()
    except OSError:
        return False
    return True


def _numba_config():
    """numba's config module if numba is imported already (else numba reads the environment
    when it is imported)."""
    if "numba" not in sys.modules:
        return None
    from numba.core import config

    return config


def configure_kernel_cache() -> Path | None:
    """Point numba's cache directory at the directory of this version of the kernels; return
    it, or None when the user chose numba's cache directory (``NUMBA_CACHE_DIR``).

    Idempotent; must run before any kernel module is imported (``import stewart_pin`` runs it).
    """
    global _configured
    if _configured is not None:
        return _configured
    if "numba" not in sys.modules:
        os.environ.setdefault(_NO_HIGHLIGHTING, "1")
    given = os.environ.get(_ENV, "")
    config = _numba_config()
    if given and given != os.environ.get(_OURS):
        return None  # the user's choice
    if not given and config is not None and config.CACHE_DIR:
        return None  # the user set numba.config.CACHE_DIR before importing the library
    key = kernel_cache_key()
    directory = _user_cache_root() / key
    if not _writable(directory):
        fallback = Path(tempfile.gettempdir()) / f"stewart-pin-{_user_id()}" / "numba" / key
        if not _writable(fallback):
            warnings.warn(
                f"no writable directory for numba's cache ({directory}, {fallback}): numba "
                "falls back to __pycache__ beside the sources, where a kernel calling another "
                "file's kernel can keep a stale copy of it; set NUMBA_CACHE_DIR",
                RuntimeWarning,
                stacklevel=2,
            )
            return None
        directory = fallback
    os.environ[_ENV] = str(directory)
    os.environ[_OURS] = str(directory)
    if config is not None:
        config.CACHE_DIR = str(directory)
    _configured = directory
    return directory


def _user_id() -> str:
    getuid = getattr(os, "getuid", None)
    return str(getuid()) if getuid is not None else os.environ.get("USERNAME", "user")


def kernel_cache_directory() -> Path | None:
    """The directory numba caches the kernels in (None: numba's default, beside the sources)."""
    configured = configure_kernel_cache()
    if configured is not None:
        return configured
    given = os.environ.get(_ENV) or getattr(_numba_config(), "CACHE_DIR", "")
    return Path(given) if given else None
