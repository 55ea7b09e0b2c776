"""The top-level command table (D-161): one home per command for where it lives and its one-line
summary, and ``weaver --help`` answered from that table alone (no command module, no PyBullet)."""

from __future__ import annotations

import subprocess
import sys

import click

from weaver_sandbox.cli import COMMANDS, main

#: What ``weaver --help`` may import of the package: the group, and the interrupt guard of its parsing.
ALLOWED = ("weaver_sandbox.cli", "weaver_sandbox.cli.common")


def test_every_command_in_the_table_loads_and_lists_the_tables_summary():
    ctx = click.Context(main)
    for name, entry in COMMANDS.items():
        command = main.get_command(ctx, name)
        assert isinstance(command, click.Command), name
        assert command.get_short_help_str(60) == entry.summary, name


def test_top_level_help_imports_no_command_module_and_no_pybullet():
    code = (f"import sys; from weaver_sandbox.cli import main\nALLOWED = {ALLOWED!r}\n"
            "try:\n    main(['--help'])\nexcept SystemExit as e:\n    assert e.code == 0, e.code\n"
            "heavy = ('pybullet', 'numpy', 'matplotlib', 'control', 'scipy', 'tqdm')\n"
            "loaded = [m for m in sys.modules if m.split('.')[0] in heavy or "
            "(m.startswith('weaver_sandbox.') and m not in ALLOWED)]\n"
            "print(sorted(loaded), file=sys.stderr)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stderr.strip() == "[]"
    for name, entry in COMMANDS.items():
        assert entry.summary in res.stdout, name
