"""The one base of the sandbox's word enums (run statuses, claim verdicts).

:class:`WordEnum` is a ``str`` enum whose ``str()`` and format are the bare value, so files, tables and
reports read the same as plain strings -- Python 3.11's ``enum.StrEnum``, written once for 3.10.
"""

from __future__ import annotations

from enum import Enum


class WordEnum(str, Enum):
    """A ``str`` enum whose ``str()``, format and JSON are the bare value (``"completed"``, not
    ``"Status.COMPLETED"``); equal to, and hashed like, that plain string."""

    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:
        return format(self.value, spec)
