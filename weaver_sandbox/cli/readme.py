"""``weaver readme``: the README's reproduction table, regenerated from the committed records."""

from __future__ import annotations

import sys

import click

from weaver_sandbox.cli.common import UserInputError


@click.command()
@click.option("--check", is_flag=True, help="Change nothing; exit 1 if README.md differs from what the records give.")
@click.option("--readme", "readme_path", type=click.Path(dir_okay=False, exists=True), default=None,
              help="The README to update (default: README.md of this checkout).")
def readme(check, readme_path):
    """Rewrite the part of README.md between the reproduce:begin and reproduce:end markers from
    docs/reproduction/quick/reproduce.json and docs/reproduction/full/reproduce.json (written by
    `weaver reproduce --record` and `weaver reproduce --full --record`), and the part between the
    performance:begin and performance:end markers (if present) from docs/performance/converge.json
    and docs/performance/validation.json."""
    from pathlib import Path

    from weaver_sandbox.studies.reproduce import readme as gen

    path = Path(readme_path) if readme_path else gen.REPO_ROOT / "README.md"
    try:
        if check:
            text = path.read_text()
            ok = gen.generated_text(text) == text
            click.echo(f"{path}: {'up to date' if ok else 'differs from the records (run: weaver readme)'}")
            sys.exit(0 if ok else 1)
        changed = gen.update_readme(path)
    except (OSError, gen.ReadmeError) as exc:  # the README unreadable or without its markers: named here
        raise UserInputError(f"{path}: {exc}") from None
    click.echo(f"{path}: {'updated' if changed else 'already up to date'}")
