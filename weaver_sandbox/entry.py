"""The ``weaver`` command's entry point (installed script and ``python -m weaver_sandbox``).

The installed script imports only this module before it calls :func:`main`, so a Ctrl-C while the
command line itself is still importing (click, the command table) is one line and exit 130 instead
of a traceback; from then on the command line handles Ctrl-C itself.
"""

import sys


def main() -> None:
    """Import the command line under a Ctrl-C guard, then run it; the exit status it chose stands."""
    try:
        _run()
    finally:
        forget_handled_interrupt()


def _run() -> None:
    try:
        from weaver_sandbox.cli import main as cli_main
    except KeyboardInterrupt:
        print("interrupted (Ctrl-C): nothing written", file=sys.stderr)
        sys.exit(130)
    cli_main()


def forget_handled_interrupt() -> None:
    """Clear CPython's process-wide "unhandled Ctrl-C" mark on the way out of :func:`main`.

    A KeyboardInterrupt that leaves a nested ``PyRun_*`` call (C code running Python source) sets that
    mark even when Python code further up catches it; a ``python -m`` process then kills itself with
    SIGINT at exit (status -2) instead of ending with the ``sys.exit(130)`` the command chose. Any later
    ``PyRun_*`` call clears it. A Ctrl-C nobody caught still sets it again as it leaves the module.
    Seen in about 4 % of SIGINTs sent as PyBullet loads (D-116).
    """
    if sys.implementation.name != "cpython":
        return
    import ctypes

    try:
        ctypes.pythonapi.PyRun_SimpleString(b"pass")
    except (AttributeError, OSError):
        pass


if __name__ == "__main__":  # ``python -m weaver_sandbox.entry`` is the ``weaver`` command too
    main()
