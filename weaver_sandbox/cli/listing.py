"""``weaver scenarios`` and ``weaver controllers``: what is available to run."""

from __future__ import annotations

import textwrap

import click

from weaver_sandbox.cli.common import UserInputError


@click.command()
@click.option("--width", type=int, default=100, show_default=True, help="Wrap descriptions at this width.")
def scenarios(width: int) -> None:
    """List the built-in scenarios (name and description). Any YAML file works as well."""
    from weaver_sandbox.config.listing import list_scenarios
    from weaver_sandbox.config.scenario import SCENARIO_DIR

    rows = list_scenarios()
    if not rows:
        click.echo(f"no scenarios in {SCENARIO_DIR}")
        return
    name_w = max(len("name"), *(len(n) for n, _ in rows))
    click.echo(f"{'name'.ljust(name_w)}  description")
    indent = " " * (name_w + 2)
    for name, description in rows:
        lines = textwrap.wrap(description or "-", width=max(20, width - name_w - 2)) or ["-"]
        click.echo(f"{name.ljust(name_w)}  {lines[0]}")
        for line in lines[1:]:
            click.echo(f"{indent}{line}")
    click.echo(f"\n{len(rows)} scenario(s) in {SCENARIO_DIR}")


@click.command()
@click.option("--kind", type=click.Choice(["leg", "posture"]), default=None, help="Only plug-ins of this kind.")
def controllers(kind: str | None) -> None:
    """List the controller plug-ins: name, kind (leg or posture), where it lives, and its parameters with
    defaults (set them in a scenario's controller.leg_params / inclination_params)."""
    from weaver_sandbox.config.keys import param_lines
    from weaver_sandbox.core.controllers import registry
    from weaver_sandbox.core.errors import InputError
    from weaver_sandbox.core.params import param_specs

    names = registry.available()
    targets = registry.registered()
    shown = 0
    for name in names:
        try:
            cls = registry.load(name)
            params = param_specs(cls.Params)
        except InputError as exc:  # a broken entry point of some installed package: say so, go on
            click.echo(f"{name}  (cannot be loaded: {exc})")
            continue
        if kind is not None and cls.kind != kind:
            continue
        shown += 1
        click.echo(f"{name}  [{cls.kind}]  {targets.get(name, '')}")
        doc = (cls.__doc__ or "").strip().splitlines()
        if doc:
            click.echo(f"    {doc[0]}")
        if not params:
            click.echo("    (no parameters)")
        for line in param_lines(params):
            click.echo(f"    {line}")
    if not shown:
        raise UserInputError(f"no controller plug-ins of kind {kind!r}") if kind else UserInputError(
            "no controller plug-ins found")
    click.echo("\nUse a leg plug-in by name (scenario controller.leg, --controller) or as 'module:Class' / "
               "'file.py:Class'; in compare/incline, 'name+inclination' adds the inclination controller.")
