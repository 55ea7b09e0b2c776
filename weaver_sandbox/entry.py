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
        import ctypes  # CPython's "unhandled Ctrl-C" mark, as cli.common.forget_handled_interrupt clears it

        if sys.implementation.name == "cpython":
            ctypes.pythonapi.PyRun_SimpleString(b"pass")
        print("interrupted (Ctrl-C): nothing written", file=sys.stderr)
        sys.exit(130)
    cli_main()
