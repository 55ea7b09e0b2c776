"""``python -m weaver_sandbox`` is the ``weaver`` command."""

from weaver_sandbox.entry import main

main()
