"""The optional dependency of the view: meshcat, imported only when a view is asked for."""

from __future__ import annotations

import importlib
from types import ModuleType

from ..errors import OptionalDependencyError

__all__ = ["require_meshcat", "meshcat_available", "INSTALL_HINT"]

INSTALL_HINT = "pip install 'stewart-pin[viz]'"


def require_meshcat() -> ModuleType:
    """The ``meshcat`` module; raises :class:`OptionalDependencyError` when it is missing.

    ``meshcat.animation`` is imported too (the view's animations need it).
    """
    try:
        meshcat = importlib.import_module("meshcat")
        importlib.import_module("meshcat.animation")
        importlib.import_module("meshcat.geometry")
    except ImportError as error:
        raise OptionalDependencyError(
            f"the browser view needs meshcat, which is not installed ({error}); "
            f"install the 'viz' extra: {INSTALL_HINT}"
        ) from None
    return meshcat


def meshcat_available() -> bool:
    """Whether :func:`require_meshcat` would succeed (imports meshcat if it can)."""
    try:
        require_meshcat()
    except OptionalDependencyError:
        return False
    return True
