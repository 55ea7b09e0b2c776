"""The one strict YAML reader of every file the sandbox reads (scenarios, sweeps, hardware configs).

Safe YAML (no Python objects) with duplicate mapping keys rejected instead of silently keeping the
last one. Every failure is a :class:`ConfigError` (an :class:`~weaver_sandbox.core.errors.InputError`)
whose ``str()`` is one bounded line
``FILE: KEY: PROBLEM[; KEY: PROBLEM ...]``, where KEY is a dotted key or a ``line L, column C`` position.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from weaver_sandbox.core.errors import MAX_PROBLEM_CHARS, MAX_QUOTED_CHARS, MAX_SHOWN_PATH_CHARS, InputError, one_line

#: Most problems one error line lists (the rest are counted).
MAX_PROBLEMS = 5


def format_problems(file: str, problems: Sequence[tuple[str, str]], limit: int = MAX_PROBLEMS) -> str:
    """``FILE: KEY: PROBLEM; ...`` with at most ``limit`` problems, then ``(and N more problem(s))``."""
    parts = [f"{key}: {one_line(p, MAX_PROBLEM_CHARS)}" if key else one_line(p, MAX_PROBLEM_CHARS)
             for key, p in problems[:limit]]
    more = f" (and {len(problems) - limit} more problem(s))" if len(problems) > limit else ""
    return f"{one_line(file, MAX_SHOWN_PATH_CHARS)}: " + "; ".join(parts) + more


class ConfigError(InputError):
    """Bad input file, with every problem found in it. ``str()`` is one line:
    ``FILE: KEY: PROBLEM[; KEY: PROBLEM ...]``; ``key`` and ``problem`` are those of the first problem
    (``key`` a dotted key or ``line L, column C``, '' for the whole file), ``problems`` all of them."""

    def __init__(self, file: str, problems: Sequence[tuple[str, str]]):
        self.problems = list(problems) or [("", "invalid")]
        key, problem = self.problems[0]
        super().__init__(problem, file=file, key=key)

    def _text(self) -> str:
        return format_problems(self.file, self.problems)


#: Builds the error to raise from (file shown, [(key, problem), ...]); a ConfigError subclass fits.
ErrorFactory = Callable[[str, list[tuple[str, str]]], Exception]


#: Bounds on what one file may be: characters, nesting depth, and nodes after alias expansion (an
#: "alias bomb" of ten nested nine-fold aliases would expand to 3e9 nodes).
MAX_TEXT_CHARS = 16_000_000
MAX_DEPTH = 64
MAX_EXPANDED_NODES = 2_000_000
_MERGE_TAG = "tag:yaml.org,2002:merge"


class _UniqueKeyLoader(yaml.SafeLoader):
    """yaml.SafeLoader that rejects duplicate mapping keys instead of keeping the last one, accepts
    merge keys (``<<: *base``; explicit keys override merged ones), reads YAML 1.2 floats with an
    exponent (``1e-05``, ``1e9``, ``1.5e0``) as numbers and refuses keys that are lists or mappings."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set = set()
        for key_node, _ in node.value:
            if key_node.tag == _MERGE_TAG:
                continue
            key = self.construct_object(key_node, deep=True)
            if isinstance(key, (list, dict)):  # `[a]: 1`, `? [a, b]`, `{a: 1}: 1`: no key of any file
                kind = "list" if isinstance(key, list) else "mapping"
                raise yaml.constructor.ConstructorError(
                    None, None, f"a mapping key must be a plain value, not a {kind}", key_node.start_mark)
            if key in seen:
                raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


    def construct_yaml_int(self, node: yaml.ScalarNode) -> int:
        """An integer, refused past :data:`MAX_INT_DIGITS` digits (Python's own limit would answer
        with a hint about ``sys.set_int_max_str_digits`` and no position)."""
        digits = sum(c.isdigit() for c in str(node.value))
        if digits > MAX_INT_DIGITS:
            raise yaml.constructor.ConstructorError(
                None, None, f"an integer of {digits} digits (at most {MAX_INT_DIGITS})", node.start_mark)
        return super().construct_yaml_int(node)


#: Most digits of an integer in a file (Python refuses to convert more than 4300 by default).
MAX_INT_DIGITS = 4000

_UniqueKeyLoader.add_constructor("tag:yaml.org,2002:int", _UniqueKeyLoader.construct_yaml_int)
# YAML 1.2 floats with an exponent that YAML 1.1 reads as strings: no dot (1e-05, 1e9) or no sign in
# the exponent (1.5e0, 1.7e308, .5e3).
_UniqueKeyLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"), list("-+0123456789."))


def _check_bounds(text: str) -> None:
    """Refuse text that is too long, nested too deep or expands (through aliases) to too many nodes;
    raises ``yaml.YAMLError`` before anything is constructed."""
    if len(text) > MAX_TEXT_CHARS:
        raise yaml.YAMLError(f"file too large ({len(text)} characters; at most {MAX_TEXT_CHARS})")
    stack: list[list] = []  # [anchor, nodes so far] of each open collection
    sizes: dict[str, int] = {}  # anchor -> nodes its node expands to
    total = 0
    for event in yaml.parse(text, Loader=_UniqueKeyLoader):  # noqa: S506 -- events only, nothing built
        if isinstance(event, yaml.CollectionStartEvent):
            stack.append([event.anchor, 1])
            if len(stack) > MAX_DEPTH:
                raise yaml.YAMLError(f"nested deeper than {MAX_DEPTH} levels")
            continue
        if isinstance(event, yaml.CollectionEndEvent):
            anchor, size = stack.pop()
        elif isinstance(event, yaml.ScalarEvent):
            anchor, size = event.anchor, 1
        elif isinstance(event, yaml.AliasEvent):
            if any(open_anchor == event.anchor for open_anchor, _ in stack):
                raise yaml.YAMLError(f"recursive alias *{event.anchor} (refers to a node that contains it)")
            anchor, size = None, sizes.get(event.anchor, 1)
        else:
            continue
        if anchor is not None:
            sizes[anchor] = size
        if stack:
            stack[-1][1] += size
        total = max(total, size)
        if total > MAX_EXPANDED_NODES or (stack and stack[-1][1] > MAX_EXPANDED_NODES):
            raise yaml.YAMLError(f"expands to more than {MAX_EXPANDED_NODES} values (aliases)")


def load_yaml_text(text: str) -> Any:
    """Parse YAML text strictly (safe types, duplicate keys rejected, size / depth / alias expansion
    bounded); raises ``yaml.YAMLError``."""
    _check_bounds(text)
    return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 -- a SafeLoader subclass


def yaml_problem(exc: yaml.YAMLError) -> tuple[str, str]:
    """(``line L, column C`` or '', problem) of a YAML parse error."""
    mark = getattr(exc, "problem_mark", None)
    where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    problem = getattr(exc, "problem", None) or str(exc)
    return where, f"YAML syntax error: {one_line(problem, MAX_PROBLEM_CHARS)}"


def show_value(value: Any) -> str:
    """Compact text of a bad input value for an error message."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return str(int(value)) if value.is_integer() else repr(value)
    if isinstance(value, str):
        return repr(one_line(value, MAX_QUOTED_CHARS))
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        return f"a list of {len(value)}"
    return repr(value) if value is not None else "null"


def read_yaml_mapping(path: str | Path, *, what: str = "settings", shown: str | None = None,
                      empty_ok: bool = False, error: ErrorFactory = ConfigError) -> dict:
    """Read ``path`` as a YAML mapping (strictly, see :func:`load_yaml_text`).

    ``what`` names the expected content in messages ("scenario sections"); ``shown`` is the file
    name used in messages (default: the path as given); ``empty_ok`` turns an empty file into ``{}``;
    ``error`` builds the exception (default :class:`ConfigError`). Raises it for a missing or
    unreadable file, a YAML syntax error or a top level that is not a mapping.
    """
    path = Path(path)
    shown = str(path) if shown is None else shown

    def fail(key: str, problem: str) -> Exception:
        return error(shown, [(key, problem)])

    try:
        if not path.is_file():
            raise fail("", "no such file" if not path.exists() else "not a file")
    except OSError as exc:  # a name too long for the filesystem, a path through a file, ...
        raise fail("", f"unusable path: {exc.strerror or type(exc).__name__}") from None
    try:
        data = load_yaml_text(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise fail("", f"cannot read: {exc}") from None
    except yaml.YAMLError as exc:
        raise fail(*yaml_problem(exc)) from None
    except ValueError as exc:  # e.g. an integer of thousands of digits (Python's int conversion limit)
        raise fail("", f"unreadable value: {exc}") from None
    if data is None and empty_ok:
        return {}
    if data is None:
        raise fail("", f"file is empty, expected a mapping of {what}")
    if not isinstance(data, dict):
        raise fail("", f"top level must be a mapping of {what} (got {show_value(data)})")
    return data
