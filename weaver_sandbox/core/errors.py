"""The error model: bad input is one class, everything else is a bug or physics.

:class:`InputError` is what a user can fix -- a file, a key in it, a value, a command-line option. It
carries ``file``, ``key`` and ``problem`` and its ``str()`` is one bounded line ``FILE: KEY: PROBLEM``
(:func:`one_line`). The CLI turns exactly this class into one line and exit code 2; a run marks
itself ``diverged`` only for numerical divergence it detects itself. Any other exception is a bug and
surfaces as one (a traceback, a non-2 exit status).

It derives from ValueError so that pydantic validators raising it report it as a validation problem.
"""

from __future__ import annotations

from typing import Any

#: Longest line an error message may be (a longer one is shortened in the middle, keeping both ends).
MAX_LINE_CHARS = 1000
#: Longest parts of a line: one problem of a file (several may share the line), the file's path shown,
#: and the text of an exception raised by a user's code (a plug-in) quoted as the cause of a problem.
MAX_PROBLEM_CHARS = 400
MAX_SHOWN_PATH_CHARS = 300
MAX_CAUSE_CHARS = 300
#: Longest value or name quoted inside a problem (``must be <= 60 (got 'steep...')``).
MAX_QUOTED_CHARS = 80


def one_line(text: Any, limit: int = MAX_LINE_CHARS) -> str:
    """``text`` with every run of whitespace (newlines too) collapsed to one space, then shortened to
    ``limit`` characters by ``...`` in the middle (a long path keeps its start and its file name)."""
    flat = " ".join(str(text).split())
    if len(flat) <= limit:
        return flat
    half = (limit - 3) // 2
    return flat[:half] + "..." + flat[len(flat) - (limit - 3 - half):]


class InputError(ValueError):
    """Bad input a user can fix: ``file`` (may be empty: a command-line option), ``key`` (a dotted key,
    an option such as ``--runs``, or empty for the whole file) and ``problem``. ``str()`` is one line."""

    def __init__(self, problem: str, *, file: str = "", key: str = "") -> None:
        self.file = str(file)
        self.key = str(key)
        self.problem = str(problem)
        super().__init__(self._text())

    def _text(self) -> str:
        """The one line ``str()`` is (a subclass with more than one problem words it itself)."""
        parts = [p for p in (self.file, self.key) if p]
        return one_line(": ".join([*parts, self.problem]))

    def __reduce__(self):
        """Pickled with its attributes (a worker process hands the error to the parent), whatever the
        subclass's constructor takes."""
        return _restore, (type(self), self.args, self.__dict__)


def _restore(cls: type[InputError], args: tuple, state: dict) -> InputError:
    """An :class:`InputError` (or subclass) unpickled without calling its constructor."""
    error = cls.__new__(cls, *args)
    Exception.__init__(error, *args)
    error.__dict__.update(state)
    return error
