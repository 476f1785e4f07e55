"""The registries of pluggable parts (stewart_pin/registry.py): names taken once, malformed
entries refused, broken plugins reported without breaking the library."""

from __future__ import annotations

from importlib import metadata

import pytest

from stewart_pin.errors import PluginError
from stewart_pin.registry import Registry


def _positive(name, value):
    if not isinstance(value, int) or value <= 0:
        raise PluginError(f"{name}: expected a positive int, got {value!r}")
    return value


def test_a_name_is_taken_once_unless_replaced_and_a_bad_value_is_refused():
    registry = Registry("number", "stewart_pin.test_numbers", _positive)
    registry.register("one", 1)
    with pytest.raises(PluginError, match="already registered"):
        registry.register("one", 11)
    registry.register("one", 11, replace=True)
    assert registry.get("one") == 11
    with pytest.raises(PluginError, match="positive int"):
        registry.register("two", -2)
    with pytest.raises(PluginError, match="non-empty string"):
        registry.register(" ", 3)
    with pytest.raises(KeyError):
        registry.get("three")
    assert registry.unknown("three") == "'three' is not one of ['one']"


class _Point:
    def __init__(self, name, value, loader):
        self.name, self.value, self.load = name, value, loader


def test_a_broken_plugin_is_listed_as_broken_and_the_others_still_load(monkeypatch):
    def fail():
        raise ImportError("no module named 'gone'")

    points = [_Point("good", "pkg:GOOD", lambda: 7), _Point("bad", "gone:X", fail),
              _Point("wrong", "pkg:W", lambda: "seven")]  # fmt: skip

    def entry_points(group):
        return points if group == "stewart_pin.test_plugins" else []

    monkeypatch.setattr(metadata, "entry_points", entry_points)
    registry = Registry("number", "stewart_pin.test_plugins", _positive)
    registry.register("builtin", 1)
    assert registry.names() == ("builtin", "good")
    with pytest.raises(PluginError, match=r"'bad' = 'gone:X'.*failed to load: ImportError"):
        registry.get("bad")
    with pytest.raises(PluginError, match="expected a positive int"):
        registry.get("wrong")
    assert set(registry.broken()) == {"bad", "wrong"}


def test_a_plugin_shadowed_by_a_part_of_its_name_is_reported_and_one_that_registers_itself_is_not(
    monkeypatch,
):
    registry = Registry("number", "stewart_pin.test_shadow", _positive)

    def registers_itself():
        registry.register("self-made", 5)
        return 5

    points = [_Point("builtin", "pkg:B", lambda: 9), _Point("self-made", "pkg:S", registers_itself)]
    group_name = "stewart_pin.test_shadow"

    def entry_points(group):
        return points if group == group_name else []

    monkeypatch.setattr(metadata, "entry_points", entry_points)
    registry.register("builtin", 1)
    assert registry.get("builtin") == 1  # the library's part stands
    assert registry.get("self-made") == 5
    assert set(registry.broken()) == {"builtin"}
    assert "shadowed" in registry.broken()["builtin"]
