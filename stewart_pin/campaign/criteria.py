"""Operability criteria: a case is operable when every named metric is at most its limit.

Metrics are those of ``metrics.json`` (:class:`~stewart_pin.simulation.Metrics`), in its units
(mm and deg for the residual motion, fractions for the usages, MPa, m), flattened with dots:
``residual_amplitude.Z``, ``stroke_usage.3`` (legs numbered 1-6, as in the files and tables),
``peak_pressure_MPa``. A criterion names one flattened metric, or a whole per-DOF or per-leg
metric (``stroke_usage``), which then stands for its largest entry.

The margin of a criterion is ``limit - value`` in the metric's units: positive means room left.
A case without metrics (it failed before its first sample) or with a NaN in a criterion's
metric is not operable.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..errors import ParameterError
from ..simulation.metrics import metrics_template

__all__ = ["flatten_metrics", "metric_names", "Criteria"]


def flatten_metrics(metrics: Mapping[str, Any]) -> dict[str, float]:
    """``metrics.json`` as one flat dict of numbers (dict entries by key, lists 1-based)."""
    flat: dict[str, float] = {}

    def visit(prefix: str, value: Any) -> None:
        if isinstance(value, dict):
            for sub, entry in value.items():
                visit(f"{prefix}.{sub}" if prefix else str(sub), entry)
        elif isinstance(value, list):
            for index, entry in enumerate(value, start=1):
                visit(f"{prefix}.{index}", entry)
        else:
            flat[prefix] = _number(value)

    visit("", {k: v for k, v in metrics.items() if k != "units"})
    return flat


def _number(value: Any) -> float:
    return math.nan if value is None else float(value)


_HIGHER_IS_BETTER = ("sensing.estimator_confidence_mean", "sensing.estimator_confidence_min")
"""Metrics a limit cannot bound (a criterion is ``value <= limit``, a group its largest
entry): the confidence gate's mean and least gain, where more is better; its
``estimator_confidence_below_fraction`` is a criterion."""


def _higher_is_better(name: str) -> bool:
    return any(name == group or name.startswith(group + ".") for group in _HIGHER_IS_BETTER)


def metric_names() -> tuple[list[str], list[str]]:
    """The flattened metric names and the grouped ones (per-DOF and per-leg metrics, at any
    depth: ``sensing.residual_tracking_amplitude`` is a group)."""
    data = {k: v for k, v in metrics_template().to_dict().items() if k != "units"}
    names = [name for name in flatten_metrics(data) if not _higher_is_better(name)]
    groups = sorted({name.rsplit(".", 1)[0] for name in names if "." in name}
                    | {name.split(".", 1)[0] for name in names if "." in name})  # fmt: skip
    return names, groups


@dataclass(frozen=True)
class Criteria:
    """The limits of a campaign, ``{metric: limit}`` in the metrics' units."""

    limits: dict[str, float]

    @classmethod
    def from_dict(cls, data: Any, where: str = "criteria") -> Criteria:
        if not isinstance(data, dict):
            raise ParameterError("expected a table of metric = limit", where)
        names, groups = metric_names()
        limits: dict[str, float] = {}
        for key, limit in data.items():
            field = f"{where}.{key}"
            if key not in names and key not in groups:
                raise ParameterError(
                    f"names no metric of metrics.json; allowed: a flattened metric "
                    f"({', '.join(names[:4])}, ...) or a group ({', '.join(groups)})",
                    field,
                )
            if isinstance(limit, bool) or not isinstance(limit, (int, float)):
                raise ParameterError(
                    f"expected a number in the metric's units, got {limit!r}", field
                )
            if not math.isfinite(limit):
                raise ParameterError(f"expected a finite limit, got {limit!r}", field)
            limits[key] = float(limit)
        return cls(limits)

    def value(self, flat: Mapping[str, float], key: str) -> float:
        """The metric a criterion looks at (the largest entry of a group)."""
        if key in flat:
            return flat[key]
        entries = [v for k, v in flat.items() if k.startswith(key + ".")]
        if not entries:
            return math.nan
        if any(math.isnan(v) for v in entries):
            return math.nan
        return max(entries)

    def margins(self, flat: Mapping[str, float] | None) -> dict[str, float]:
        """``limit - value`` per criterion (NaN without metrics)."""
        if flat is None:
            return {key: math.nan for key in self.limits}
        return {key: limit - self.value(flat, key) for key, limit in self.limits.items()}

    def operable(self, flat: Mapping[str, float] | None) -> bool:
        """Every margin at least zero (and none NaN)."""
        if flat is None:
            return False
        return all(m >= 0.0 for m in self.margins(flat).values())
