"""The campaign's plots (matplotlib, Agg backend, PNG): see :mod:`.report`."""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["limiting_hs_polar", "operable_share", "workability_bars"]


def _figure(size: tuple[float, float]):
    """A figure of its own (no pyplot state: any backend, any thread)."""
    from matplotlib.figure import Figure

    return Figure(figsize=size)


def _label(values: dict[str, Any]) -> str:
    parts = []
    for path, value in values.items():
        short = path.split(".")[-1]
        if short == "tp" and isinstance(value, float):
            parts.append(f"Tp {value:g} s")
        elif isinstance(value, float):
            parts.append(f"{short} {value:g}")
        else:
            parts.append(f"{value}")
    return ", ".join(parts) or "all"


def _groups(table, drop: tuple[str, ...]):
    groups: dict[tuple, list[dict[str, Any]]] = defaultdict(list)
    labels: dict[tuple, dict[str, Any]] = {}
    for entry in table:
        rest = {k: v for k, v in entry.items() if k not in drop and k != "limit"}
        key = tuple(sorted(rest.items(), key=lambda kv: kv[0]))
        groups[key].append(entry)
        labels[key] = rest
    def order(key):
        return [(0, v, "") if isinstance(v, (int, float)) else (1, 0.0, str(v)) for _, v in key]

    return [(labels[k], groups[k]) for k in sorted(groups, key=order)]


def limiting_hs_polar(table, report: dict[str, str], path: Path) -> Path:
    """Limiting Hs [m] against the wave heading, one closed curve per other combination.

    The heading is the direction the waves travel to, from the bow (up) towards starboard
    (clockwise): 180 deg is head seas. When every heading lies in [0, 180] deg the curve is
    mirrored onto the other side (headings beta and -beta are mirror images of each other,
    see :mod:`stewart_pin.ship.rao`), so that it closes as a rose; the campaign's own
    headings are the filled markers.
    """
    heading = report["heading"]
    fig = _figure((6.4, 6.4))
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    mirrored = False
    for label, entries in _groups(table, (heading,)):
        points = sorted((e[heading], e["limit"]) for e in entries)
        theta = np.array([p[0] for p in points])
        radius = np.array([0.0 if math.isnan(p[1]) else p[1] for p in points])
        line_theta, line_radius = theta, radius
        if len(theta) > 1 and theta.min() >= -1e-9 and theta.max() <= math.pi + 1e-9:
            inner = slice(-2, 0, -1) if theta[-1] >= math.pi - 1e-9 else slice(None, 0, -1)
            line_theta = np.concatenate([theta, 2 * math.pi - theta[inner], theta[:1]])
            line_radius = np.concatenate([radius, radius[inner], radius[:1]])
            mirrored = True
        (line,) = ax.plot(line_theta, line_radius, label=_label(label))
        ax.plot(theta, radius, "o", color=line.get_color())
    ax.set_title("Limiting significant wave height Hs [m] per wave heading\n"
                 "(heading = where the waves travel to; 0 following, 180 head seas)"
                 + ("\nmarkers: the campaign's headings; lines: mirrored to port" if mirrored
                    else ""), fontsize=10)  # fmt: skip
    ax.set_rlabel_position(135)
    ax.legend(loc="lower left", bbox_to_anchor=(-0.1, -0.12), fontsize=8)
    return _save(fig, path)


def operable_share(table, spec, path: Path, levels: int = 24) -> Path:
    """Share of the cases operable at each Hs (rows) and Tp (columns), over the other axes."""
    tp_path = spec.report["tp"]
    hs_path = spec.report["hs"]
    tps = sorted({e[tp_path] for e in table})
    if spec.search is not None:
        low, high = spec.search["range"]
        hs_levels = np.linspace(low, high, levels)
    else:
        hs_levels = np.array(sorted(spec.si({hs_path: v})[hs_path] for v in spec.axes[hs_path]))
    share = np.zeros((len(hs_levels), len(tps)))
    for j, tp in enumerate(tps):
        entries = [e for e in table if e[tp_path] == tp]
        limits = np.array([-np.inf if math.isnan(e["limit"]) else e["limit"] for e in entries])
        for i, hs in enumerate(hs_levels):
            share[i, j] = float(np.mean(hs <= limits + 1e-12))
    fig = _figure((6.4, 4.8))
    ax = fig.add_subplot()
    mesh = ax.pcolormesh(
        np.arange(len(tps) + 1) - 0.5, _edges(hs_levels), 100.0 * share,
        cmap="RdYlGn", vmin=0.0, vmax=100.0, shading="flat",
    )  # fmt: skip
    ax.set_xticks(range(len(tps)), [f"{t:g}" for t in tps])
    ax.set_xlabel("peak period Tp [s]")
    ax.set_ylabel("significant wave height Hs [m]")
    others = [p.split(".")[-1] for p in spec.axes if p not in (tp_path, hs_path)]
    ax.set_title(f"Operable share of the cases [%] (over {', '.join(others) or 'the cases'})",
                 fontsize=10)  # fmt: skip
    fig.colorbar(mesh, ax=ax, label="operable [%]")
    return _save(fig, path)


def _edges(centres: np.ndarray) -> np.ndarray:
    if len(centres) == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    mid = 0.5 * (centres[1:] + centres[:-1])
    return np.concatenate([[2 * centres[0] - mid[0]], mid, [2 * centres[-1] - mid[-1]]])


def workability_bars(rows, report: dict[str, str], scatter, path: Path) -> Path:
    """Percentage of the scatter diagram's sea states workable, per heading (bars grouped by
    the other axes)."""
    heading = report["heading"]
    groups = _groups([{**r, "limit": 0.0} for r in rows], (heading, "workable_percent"))
    headings = sorted({r[heading] for r in rows}) if rows and heading in rows[0] else [None]
    fig = _figure((6.4, 4.0))
    ax = fig.add_subplot()
    width = 0.8 / max(1, len(groups))
    for g, (label, entries) in enumerate(groups):
        by_heading = {e.get(heading): e["workable_percent"] for e in entries}
        xs = np.arange(len(headings)) + (g - (len(groups) - 1) / 2) * width
        ax.bar(xs, [by_heading.get(h, 0.0) for h in headings], width, label=_label(label))
    ticks = [f"{math.degrees(h):.0f}" if h is not None else "-" for h in headings]
    ax.set_xticks(range(len(headings)), ticks)
    ax.set_xlabel("wave heading [deg] (where the waves travel to; 180 head seas)")
    ax.set_ylabel("workable sea states [%]")
    ax.set_ylim(0, 100)
    ax.set_title("Workability over the scatter diagram", fontsize=10)
    if len(groups) > 1 or groups and groups[0][0]:
        ax.legend(fontsize=8)
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path
