"""A campaign's input (TOML), validated whole before anything runs.

```toml
name = "supply-vessel-operability"
seed = 1                  # each case's seeds derive from it and the case's values (seeds.py)
base = "base.toml"        # a run spec file (relative to this file), or an inline [base] table
keep = "metrics"          # "all": keep each case's series.h5; "metrics": delete it when done
[grid]                    # every combination; keys are dotted paths into the run spec (axes.py)
"ship_motion.spectrum.hs" = ["0.5 m", "1 m"]
"ship_motion.heading" = ["0 deg", "90 deg", "180 deg"]
"controller.name" = ["pid", "adaptive-robust"]
[criteria]                # a case is operable when every metric is at most its limit
"residual_amplitude.Z" = 50.0    # the units of metrics.json (mm, deg)
"stroke_usage" = 0.9             # a per-leg metric: its largest entry
[search]                  # optional: bisect this axis per combination of the grid's axes
axis = "ship_motion.spectrum.hs"
range = ["0.25 m", "4 m"]
tolerance = "0.05 m"
[screen]                  # optional: decide clear cases in the frequency domain (screening.py)
method = "frequency"
margin = 0.3              # no decision within 30 % of a limit: those cases run in time domain
[report]                  # optional: which axes the plots read (these are the defaults)
hs = "ship_motion.spectrum.hs"
tp = "ship_motion.spectrum.tp"
heading = "ship_motion.heading"
```

Every case's run spec is built (:meth:`RunSpec.from_dict`) and its ship motion, sensor and
controller are constructed once per distinct table, so a bad path or value fails here with the
library's own message, prefixed by the axis (``grid."ship_motion.spectrum.hs"``). A search's
range ends and midpoints are checked the same way (the ends, which bound every midpoint).

Seeds: when a case's ship motion is random (its source class says so: ``ShipMotion.random``,
``takes_seed``: an irregular sea, a paper spectrum scenario, a random plugin),
``ship_motion.seed`` is set per case, and ``sensor.seed`` when it has a sensor table, unless
the grid itself makes that seed an axis (see :mod:`.seeds`).
"""

from __future__ import annotations

import copy
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ConfigFileError, ParameterError, StewartPinError
from ..params import read_toml
from ..params.units import convert_to_si
from ..simulation import RunSpec
from .axes import SI_UNITS, set_path, si_value
from .criteria import Criteria
from .screening import PREDICTED, ScreenOptions, predicts
from .search import Bisection, expected_runs
from .seeds import case_seed

__all__ = [
    "CampaignSpec",
    "Case",
    "Chain",
]

KEEP = ("all", "metrics")
_KEYS = ("name", "seed", "base", "keep", "grid", "criteria", "search", "report", "screen")
_REPORT_DEFAULTS = {
    "hs": "ship_motion.spectrum.hs",
    "tp": "ship_motion.spectrum.tp",
    "heading": "ship_motion.heading",
}


@dataclass(frozen=True)
class Case:
    """One run of a campaign.

    Attributes:
        id: Its name, and its directory's under ``cases/`` (``c0003``; ``s002-05`` in a search:
            combination 2, its sixth run).
        values: Axis path -> value in SI (strings stay strings), in the spec's axis order.
        run: The run spec's dict form (:meth:`RunSpec.to_dict`), seeds set.
    """

    id: str
    values: dict[str, Any]
    run: dict[str, Any] = field(repr=False)


@dataclass(frozen=True)
class Chain:
    """One search: a combination of the grid's axes and the bisection along the searched one."""

    index: int
    values: dict[str, Any]
    raw: dict[str, Any]


@dataclass(frozen=True)
class CampaignSpec:
    """A campaign (see the module docstring); build it with :meth:`from_toml` or
    :meth:`from_dict`."""

    name: str
    seed: int
    base: dict[str, Any]
    keep: str
    axes: dict[str, tuple[Any, ...]]
    criteria: Criteria
    search: dict[str, Any] | None
    report: dict[str, str]
    screen: ScreenOptions | None = None
    text: str = field(default="", repr=False, compare=False)

    # ------------------------------------------------------------------ reading
    @classmethod
    def from_toml(cls, path: str | Path) -> CampaignSpec:
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise ConfigFileError(f"{path}: no such campaign spec") from None
        data = read_toml(path)
        return cls.from_dict(data, root=path.parent, text=text)

    @classmethod
    def from_dict(cls, data: Any, root: str | Path = ".", text: str = "") -> CampaignSpec:
        """Build and validate (every case built; see the module docstring)."""
        if not isinstance(data, dict):
            raise ParameterError("a campaign spec is a table")
        unknown = sorted(set(data) - set(_KEYS))
        if unknown:
            raise ParameterError(f"unknown key; allowed: {list(_KEYS)}", unknown[0])
        name = data.get("name", "campaign")
        if not isinstance(name, str) or not name or any(c in name for c in "/\\\x00"):
            raise ParameterError(f"expected a non-empty name without '/', got {name!r}", "name")
        seed = data.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ParameterError(f"expected a whole number >= 0, got {seed!r}", "seed")
        keep = data.get("keep", "metrics")
        if keep not in KEEP:
            raise ParameterError(f"{keep!r} is not one of {list(KEEP)}", "keep")
        base = _base(data.get("base"), Path(root))
        axes = _axes(data.get("grid", {}))
        if "criteria" not in data:
            raise ParameterError("missing: a table of metric = limit", "criteria")
        criteria = Criteria.from_dict(data["criteria"])
        search = _search(data.get("search"), axes)
        if not axes and search is None:
            raise ParameterError("empty: give at least one axis (or a [search])", "grid")
        report = dict(_REPORT_DEFAULTS)
        given = data.get("report", {})
        if not isinstance(given, dict):
            raise ParameterError("expected a table", "report")
        for key, value in given.items():
            if key not in _REPORT_DEFAULTS or not isinstance(value, str):
                raise ParameterError(
                    f"expected one of {list(_REPORT_DEFAULTS)} = an axis path", f"report.{key}"
                )
            report[key] = value
        screen = None
        if "screen" in data:
            screen = ScreenOptions.from_spec(data["screen"])
            if not predicts(criteria):
                raise ParameterError(
                    f"no criterion names a metric the screen predicts ({', '.join(PREDICTED)}): "
                    "it would decide nothing",
                    "screen",
                )
        spec = cls(name, seed, base, keep, axes, criteria, search, report, screen, text)
        spec.validate()
        return spec

    # ------------------------------------------------------------------ cases
    @property
    def combinations(self) -> list[dict[str, Any]]:
        """Every combination of the grid's axes, as given (raw values), in grid order."""
        paths = list(self.axes)
        return [dict(zip(paths, values, strict=True))
                for values in itertools.product(*self.axes.values())]  # fmt: skip

    def si(self, raw: dict[str, Any]) -> dict[str, Any]:
        return {path: si_value(value, f"grid.{path!r}") for path, value in raw.items()}

    def build_case(self, case_id: str, raw: dict[str, Any], searched: Any = None) -> Case:
        """The case with the grid values ``raw`` (and the searched axis at ``searched``)."""
        run = copy.deepcopy(self.base)
        for path, value in raw.items():
            run = set_path(run, path, value, f"grid.{path!r}")
        values = self.si(raw)
        seeded = dict(values)
        if self.search is not None:
            run = set_path(run, self.search["axis"], searched, "search.axis")
            values[self.search["axis"]] = searched
        for stream in self._seed_streams(run):
            run = set_path(run, stream, case_seed(self.seed, seeded, stream), stream)
        run["name"] = f"{self.name}-{case_id}"[:200]
        return Case(case_id, values, run)

    def grid_cases(self) -> list[Case]:
        """The cases of a campaign without a search."""
        return [self.build_case(f"c{i:04d}", raw) for i, raw in enumerate(self.combinations)]

    def chains(self) -> list[Chain]:
        """The searches of a campaign with a search (one per grid combination)."""
        return [Chain(i, self.si(raw), raw) for i, raw in enumerate(self.combinations)]

    def bisection(self) -> Bisection:
        low, high = self.search["range"]
        return Bisection(low, high, self.search["tolerance"])

    def max_cases(self) -> int:
        if self.search is None:
            return len(self.combinations)
        low, high = self.search["range"]
        return len(self.combinations) * expected_runs(low, high, self.search["tolerance"])

    def _seed_streams(self, run: dict[str, Any]) -> list[str]:
        """The seeds the case's run spec takes: a random sea's, a noisy sensor's."""
        from ..ship import MOTION_TYPES

        streams = []
        motion = run.get("ship_motion", {})
        kind = motion.get("type") if isinstance(motion, dict) else None
        source = MOTION_TYPES.get(kind) if isinstance(kind, str) and kind in MOTION_TYPES else None
        if source is not None and source.takes_seed(motion):  # (a random source: see .random)
            streams.append("ship_motion.seed")
        if run.get("sensor"):
            streams.append("sensor.seed")
        return [s for s in streams if s not in self.axes and s != (self.search or {}).get("axis")]

    # ------------------------------------------------------------------ validation
    def validate(self) -> None:
        """Build every case (a search's with both ends of its range); raise the first error.

        Each axis value is first tried alone on the base, so that an error names its axis
        (``grid."ship_motion.heading"``: the library's message); then every combination.
        """
        checker = _PartChecker()
        search = self.search
        first_end = None if search is None else search["range"][0]
        for path, values in self.axes.items():
            for value in values:
                self._check(checker, {path: value}, first_end, f"grid.{path!r}", repr(value))
        if search is not None:
            for end in search["range"]:
                self._check(checker, {}, end, "search.range", f"{search['axis']} = {end!r}")
        for raw in self.combinations or [{}]:
            for searched in ([None] if search is None else search["range"]):
                where = ", ".join(f"{p} = {v!r}" for p, v in raw.items())
                self._check(checker, raw, searched, "grid", f"the case {where}")

    def _check(self, checker, raw, searched, field_name: str, what: str) -> None:
        try:
            checker.check(self.build_case("check", raw, searched).run)
        except StewartPinError as error:
            raise ParameterError(f"{what}: {error}", field_name) from None

    def to_dict(self) -> dict[str, Any]:
        """The resolved spec (the base as a full run spec), JSON-ready: stored in the campaign
        directory to read it back and to refuse another campaign's directory."""
        search = None
        if self.search is not None:
            search = {**self.search, "range": list(self.search["range"])}
        screen = {} if self.screen is None else {"screen": self.screen.to_dict()}
        return {
            "name": self.name,
            "seed": self.seed,
            "keep": self.keep,
            "base": self.base,
            "grid": {path: list(values) for path, values in self.axes.items()},
            "criteria": dict(self.criteria.limits),
            "search": search,
            "report": dict(self.report),
            **screen,
        }

    @classmethod
    def from_resolved(cls, data: dict[str, Any]) -> CampaignSpec:
        """Read back :meth:`to_dict` (no revalidation: it was valid when stored)."""
        search = data["search"]
        if search is not None:
            search = {**search, "range": tuple(search["range"])}
        return cls(
            data["name"],
            data["seed"],
            data["base"],
            data["keep"],
            {path: tuple(values) for path, values in data["grid"].items()},
            Criteria(dict(data["criteria"])),
            search,
            dict(data["report"]),
            ScreenOptions.from_spec(data["screen"]) if data.get("screen") else None,
        )

    def fingerprint(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))


# ---------------------------------------------------------------------- parsing helpers
def _base(given: Any, root: Path) -> dict[str, Any]:
    if given is None:
        raise ParameterError("missing: a run spec file or an inline [base] table", "base")
    try:
        if isinstance(given, str):
            path = (root / given).expanduser()
            if not path.is_file():
                raise ConfigFileError(f"base: {path}: no such run spec file")
            spec = RunSpec.from_toml(path)
        elif isinstance(given, dict):
            spec = RunSpec.from_dict(given)
        else:
            raise ParameterError("expected a file name or a table", "base")
    except ParameterError as error:
        if error.field.startswith("base"):
            raise
        raise ParameterError(str(error), f"base.{error.field}" if error.field else "base") from None
    return spec.to_dict()


def _axes(grid: Any) -> dict[str, tuple[Any, ...]]:
    if not isinstance(grid, dict):
        raise ParameterError("expected a table of axis path = [values]", "grid")
    axes: dict[str, tuple[Any, ...]] = {}
    for path, values in grid.items():
        where = f"grid.{path!r}"
        if not isinstance(values, list) or not values:
            raise ParameterError("expected a non-empty array of values", where)
        si = [si_value(value, where) for value in values]
        if len({json.dumps(v) for v in si}) != len(si):
            raise ParameterError(f"repeats a value: {values}", where)
        axes[path] = tuple(values)
    return axes


def _search(data: Any, axes: dict[str, Any]) -> dict[str, Any] | None:
    if data is None:
        return None
    if not isinstance(data, dict):
        raise ParameterError("expected a table (axis, range, tolerance)", "search")
    unknown = sorted(set(data) - {"axis", "range", "tolerance"})
    if unknown:
        raise ParameterError("unknown key; allowed: ['axis', 'range', 'tolerance']",
                             f"search.{unknown[0]}")  # fmt: skip
    for key in ("axis", "range", "tolerance"):
        if key not in data:
            raise ParameterError("missing", f"search.{key}")
    axis = data["axis"]
    if not isinstance(axis, str) or not axis:
        raise ParameterError("expected an axis path", "search.axis")
    if axis in axes:
        raise ParameterError("is also a grid axis: search it or grid it, not both", "search.axis")
    ends = data["range"]
    if not isinstance(ends, list) or len(ends) != 2:
        raise ParameterError("expected [low, high]", "search.range")
    unit = _unit_of(ends[0], "search.range")
    low, high = (convert_to_si(end, unit, "search.range") for end in ends)
    tolerance = convert_to_si(data["tolerance"], unit, "search.tolerance")
    Bisection(low, high, tolerance)  # checks the numbers
    return {"axis": axis, "range": (low, high), "tolerance": tolerance, "unit": unit}


def _unit_of(value: Any, where: str) -> str:
    """The SI unit a quantity converts to ("1" for a bare number)."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return "1"
    for unit in SI_UNITS:
        try:
            convert_to_si(value, unit, where)
            return unit
        except StewartPinError:
            continue
    raise ParameterError(f"{value!r} is not a quantity (\"0.25 m\" or a bare SI number)", where)


class _PartChecker:
    """Builds the run spec, and each distinct ship motion, sensor and controller once."""

    def __init__(self) -> None:
        self._seen: set[str] = set()

    def _once(self, kind: str, table: Any, build) -> None:
        key = kind + json.dumps(table, sort_keys=True, default=str)
        if key not in self._seen:
            build()
            self._seen.add(key)

    def check(self, run: dict[str, Any]) -> None:
        from .. import runner
        from ..ship import motion_from_spec, sensor_from_spec

        spec = RunSpec.from_dict(run)
        self._once("ship_motion", spec.ship_motion,
                   lambda: motion_from_spec(spec.ship_motion, "ship_motion"))  # fmt: skip
        self._once("sensor", spec.sensor, lambda: sensor_from_spec(spec.sensor, "sensor"))
        context = [spec.controller, spec.model_payload.to_dict(), spec.platform.to_dict(),
                   spec.hydraulics.to_dict()]  # fmt: skip
        self._once("controller", context, lambda: runner.build_controller(spec))

