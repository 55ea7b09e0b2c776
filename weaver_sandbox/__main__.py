"""``python -m weaver_sandbox`` is the ``weaver`` command."""

import sys

try:
    from weaver_sandbox.cli import main
except KeyboardInterrupt:  # Ctrl-C while the command line loads, before the command handles it itself
    print("interrupted (Ctrl-C): nothing written", file=sys.stderr)
    sys.exit(130)

main()
