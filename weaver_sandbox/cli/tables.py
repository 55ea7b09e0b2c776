"""Plain-text tables on stdout: left-aligned columns, numbers to 4 significant digits."""

from __future__ import annotations

import click

#: The headline metrics :func:`print_metrics_table` shows by default (keys of metrics.json).
HEADLINE_METRICS = ("distance_m", "mean_velocity_mps", "mean_power_w", "cot", "roll_var_rad2", "pitch_var_rad2",
                    "roughness_ra_m")


def echo_table(rows) -> None:
    """Rows of strings as left-aligned columns."""
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for r in rows:
        click.echo("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip())


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return "-" if value is None else str(value)


def print_metrics_table(rows: dict[str, dict], keys=None) -> None:
    """A plain table: one row per run (or controller), headline metrics as columns."""
    keys = keys or HEADLINE_METRICS
    header = ["run", *keys]
    table = [header] + [[name, *(_fmt(m.get(k)) for k in keys)] for name, m in rows.items()]
    widths = [max(len(r[i]) for r in table) for i in range(len(header))]
    for r in table:
        click.echo("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)))
