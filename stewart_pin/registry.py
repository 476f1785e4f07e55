"""Named registries of the pluggable parts: controllers, faults, estimators.

One :class:`Registry` per role maps a name (the ``name`` or ``type`` key of a spec table) to an
entry (a controller's spec class and factory, a fault class, ...). The library registers its
own parts when the role's module is imported; an installed package adds more through an entry
point of the role's group, Python's standard plugin mechanism, with no code in this repository::

    # the plugin's pyproject.toml
    [project.entry-points."stewart_pin.controllers"]
    velocity-ff = "my_package.controller:ENTRY"

The entry point's object is handed to the registry's ``check`` (which builds or validates the
entry); the group is read once, the first time a name is looked up or listed. A plugin that
fails to import does not break the library: its name is listed as broken and asking for it
raises :class:`~stewart_pin.errors.PluginError` with the reason.

A registry is process-wide state: :meth:`Registry.register` at run time (a notebook, a test)
adds a part for the rest of the process; in a multi-process campaign each worker must import
the module that registers it (an installed plugin does this by itself).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from importlib import metadata
from typing import Any, Generic, TypeVar

from .errors import PluginError

__all__ = ["Registry"]

T = TypeVar("T")


class Registry(Generic[T]):
    """Names to entries of one pluggable role.

    Args:
        role: What the entries are, for messages (``"controller"``).
        group: The entry-point group installed plugins use (``"stewart_pin.controllers"``).
        check: Turns what is registered (or what an entry point loads) into an entry, or raises
            :class:`PluginError` saying what the role takes; called with ``(name, value)``.
    """

    def __init__(self, role: str, group: str, check: Callable[[str, Any], T]) -> None:
        self.role = role
        self.group = group
        self._check = check
        self._entries: dict[str, T] = {}
        self._broken: dict[str, str] = {}
        self._plugins_read = False

    # ------------------------------------------------------------------ filling
    def register(self, name: str, value: Any, *, replace: bool = False) -> T:
        """Add ``value`` under ``name`` (checked first); returns the entry.

        Raises:
            PluginError: a name that is not a non-empty string, a name already taken (unless
                ``replace``), or a value the role does not take.
        """
        if not isinstance(name, str) or not name or name != name.strip():
            raise PluginError(f"a {self.role} name is a non-empty string, got {name!r}")
        if name in self._entries and not replace:
            raise PluginError(
                f"a {self.role} named {name!r} is already registered; pass replace=True to "
                "replace it, or choose another name"
            )
        entry = self._check(name, value)
        self._entries[name] = entry
        return entry

    def unregister(self, name: str) -> None:
        """Remove ``name`` (a part registered at run time, e.g. by a test)."""
        self._entries.pop(name, None)

    def _read_plugins(self) -> None:
        if self._plugins_read:
            return
        self._plugins_read = True
        for point in metadata.entry_points(group=self.group):
            where = f"entry point {point.name!r} = {point.value!r} of group {self.group!r}"
            if point.name in self._entries:  # the library's part, or one registered at run time
                self._broken[point.name] = (
                    f"{where} is shadowed by the {self.role} of the same name registered "
                    "before it (rename the plugin's entry point)"
                )
                continue
            try:
                value = point.load()
                if point.name in self._entries:  # its module registered it on import
                    continue
                self.register(point.name, value)
            except PluginError as error:
                self._broken[point.name] = f"{where}: {error}"
            except Exception as error:  # noqa: BLE001 - any import failure of a plugin
                reason = f"{type(error).__name__}: {error}"
                self._broken[point.name] = f"{where} failed to load: {reason}"

    # ------------------------------------------------------------------ reading
    def get(self, name: str) -> T:
        """The entry of ``name``.

        Raises:
            KeyError: no such name (callers turn it into their spec error with :meth:`unknown`).
            PluginError: ``name`` is an installed plugin that could not be loaded.
        """
        self._read_plugins()
        if name in self._entries:
            return self._entries[name]
        if name in self._broken:  # (a plugin that failed to load)
            raise PluginError(self._broken[name])
        raise KeyError(name)

    def unknown(self, name: Any) -> str:
        """The message for a name that is not registered: what it got, what is allowed."""
        return f"{name!r} is not one of {list(self.names())}"

    def names(self) -> tuple[str, ...]:
        """The registered names, the library's first, in registration order."""
        self._read_plugins()
        return tuple(self._entries)

    def broken(self) -> dict[str, str]:
        """Installed plugins that failed to load, or that a part of the same name shadows:
        name -> reason."""
        self._read_plugins()
        return dict(self._broken)

    def __contains__(self, name: object) -> bool:
        self._read_plugins()
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self.names())

    def __repr__(self) -> str:
        return f"Registry({self.role!r}, {list(self._entries)})"
