"""Reproduce the paper's Section 4: four scenarios, three controllers, one comparison table."""

from __future__ import annotations

from pathlib import Path

from ._atomic import atomic_write_text
from .paper import PAPER_LEG_ERRORS, comparison_rows, format_table
from .simulation.spec import PAPER_CONTROLLERS, PAPER_SCENARIOS, paper_run_spec

__all__ = ["reproduce"]

_NOTES = """\
Conditions: the plant carries 21 t while the controllers' model believes 16 t; Table 1 hydraulics
with the defaults of PARAMETERS.md (7 MPa valve rating, both leakages, 80 Hz spool); ideal
sensors; roll about the ship frame's origin (the base centre). Residual motion is the platform's
pose error in the inertial frame, amplitude after the start-up transient (roll-sine: t >= 10 s;
others: t >= 5 s). The wave-spectrum series are ours (the paper gives no amplitudes): see
`stewart_pin.ship.scenarios`; for them compare the ratio between controllers rather than the
absolute figures. "pid" is the paper's traditional PID (a PI loop); "pid-ff" adds velocity
feedforward (no paper figures).
"""


def reproduce(
    scenarios=PAPER_SCENARIOS,
    controllers=PAPER_CONTROLLERS,
    out: str | Path | None = None,
    results: str | Path | None = None,
    duration_scale: float = 1.0,
    progress: bool = False,
) -> str:
    """Run every (scenario, controller) pair, write the Markdown table to ``out``; return it."""
    from .runner import run

    rows = []
    leg_rows = []
    ratios = []
    summary: dict[tuple[str, str], dict[str, float]] = {}
    for scenario in scenarios:
        for controller in controllers:
            default = paper_run_spec(scenario, controller)
            spec = paper_run_spec(scenario, controller, default.duration * duration_scale)
            directory = Path(results) / spec.name if results else None
            result = run(spec, directory, progress=progress)
            residual = result.metrics.residual_amplitude
            summary[(scenario, controller)] = residual
            rows += [
                (scenario, controller, *row)
                for row in comparison_rows(scenario, controller, residual)
            ]
            paper_legs = PAPER_LEG_ERRORS.get(scenario, {}).get(controller)
            if paper_legs:
                leg_rows.append(
                    (scenario, controller, paper_legs, result.metrics.leg_error_amplitude_mm)
                )
    for scenario, dofs in (
        ("heave-spectrum", ("Z",)),
        ("roll-spectrum", ("Y", "Rx")),
        ("heave-sine", ("Z",)),
        ("roll-sine", ("Y", "Z", "Rx")),
    ):
        if (scenario, "pid") in summary and (scenario, "adaptive-robust") in summary:
            for dof in dofs:
                ours = summary[(scenario, "pid")][dof] / max(
                    summary[(scenario, "adaptive-robust")][dof], 1e-300
                )
                from .paper import PAPER_RESULTS

                paper = PAPER_RESULTS[scenario]
                theirs = paper["pid"].get(dof, float("nan")) / paper["adaptive-robust"].get(
                    dof, float("nan")
                )
                ratios.append((scenario, dof, theirs, ours))
    text = [
        "# The paper's results reproduced",
        "",
        _NOTES,
        "## Residual motion",
        "",
        format_table(rows, markdown=True),
        "",
    ]
    if leg_rows:
        text += [
            "## Leg tracking error amplitude [mm], roll-sine",
            "",
            "| controller | source | leg 1 | leg 2 | leg 3 | leg 4 | leg 5 | leg 6 |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for _, controller, paper_legs, ours in leg_rows:
            text.append(
                f"| {controller} | paper | " + " | ".join(f"{x:.3g}" for x in paper_legs) + " |"
            )
            text.append(
                f"| {controller} | stewart-pin | " + " | ".join(f"{x:.3g}" for x in ours) + " |"
            )
        text.append("")
    if ratios:
        text += [
            "## PID residual / adaptive robust residual",
            "",
            "| scenario | DOF | paper | stewart-pin |",
            "|---|---|---|---|",
        ]
        text += [f"| {s} | {d} | {p:.3g} | {o:.3g} |" for s, d, p, o in ratios]
        text.append("")
    markdown = "\n".join(text)
    if out is not None:
        atomic_write_text(out, markdown)
    return markdown
