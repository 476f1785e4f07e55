"""The browser view (MeshCat), optional: the ``viz`` extra (``pip install 'stewart-pin[viz]'``).

* :class:`~stewart_pin.viz.scene.StewartScene`: the platform drawn through Pinocchio's MeshCat
  visualiser from the URDF's visual geometry; a pose (:meth:`show_pose`) or a results series as
  an animation in the inertial frame (:meth:`animate`), with a ghost of the payload at the
  desired pose plus the residual magnified. The world's z is down; the scene's root node carries
  a 180 deg rotation about x so that MeshCat (z up) shows the platform upright.
* :func:`write_view_html`: a standalone page (no server), optionally opened at a time.
* :func:`serve_view` / :class:`MeshcatServer`: a live meshcat server on free localhost ports,
  owned and stopped by its process id.
* :func:`view_command`: ``stewart-pin view``.

Importing this package does not import meshcat; asking for a view without it raises
:class:`~stewart_pin.errors.OptionalDependencyError` with the install command.
"""

from __future__ import annotations

import importlib
from typing import Any

from ._deps import INSTALL_HINT, meshcat_available, require_meshcat

__all__ = [
    "INSTALL_HINT",
    "meshcat_available",
    "require_meshcat",
    "StewartScene",
    "OfflineWindow",
    "MeshcatServer",
    "build_scene",
    "write_view_html",
    "serve_view",
    "view_command",
]

_LAZY = {
    "StewartScene": "scene",
    "OfflineWindow": "scene",
    "MeshcatServer": "server",
    "build_scene": "view",
    "write_view_html": "view",
    "serve_view": "view",
    "view_command": "view",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{module}"), name)
