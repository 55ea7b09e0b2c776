"""The ``weaver`` command's entry point (installed script and ``python -m weaver_sandbox``).

The installed script imports only this module before it calls :func:`main`, so a Ctrl-C while the
command line itself is still importing (click, the command table) is one line and exit 130 instead
of a traceback; from then on the command line handles Ctrl-C itself.
"""

import sys


def main() -> None:
    """Import the command line under a Ctrl-C guard, then run it."""
    try:
        from weaver_sandbox.cli import main as cli_main
    except KeyboardInterrupt:
        print("interrupted (Ctrl-C): nothing written", file=sys.stderr)
        sys.exit(130)
    cli_main()
