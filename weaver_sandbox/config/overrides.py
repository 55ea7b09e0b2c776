"""``key.path=value`` overrides of a parsed config mapping (the CLI's ``--set``), applied before
validation so they are checked like the file. Values are parsed as YAML (``terrain.angle_deg=25``,
``goal.distance_m=null``, ``terrain={type: testbed}``). Messages quote an override clipped to 80
characters, so a megabyte ``--set`` gives one short line."""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from typing import Any

import yaml

from weaver_sandbox.config.loader import ConfigError, ErrorFactory, load_yaml_text, show_value

#: Longest dotted key an override may have (the longest real one is under 60 characters).
MAX_OVERRIDE_KEY_CHARS = 200


def parse_override(text: str, shown: str, error: ErrorFactory = ConfigError) -> tuple[list[str], Any]:
    """Split ``key.path=value`` into key parts and the YAML-parsed value."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise error(shown, [(f"override {show_value(text)}", "must look like key.path=value")])
    parts = key.split(".")
    if len(key) > MAX_OVERRIDE_KEY_CHARS or any(not re.fullmatch(r"[A-Za-z0-9_]+", p) for p in parts):
        raise error(shown, [(f"override {show_value(text)}",
                             f"bad key {show_value(key)} (dotted names like terrain.angle_deg)")])
    try:
        value = load_yaml_text(raw) if raw.strip() else None
    except (yaml.YAMLError, ValueError) as exc:
        problem = getattr(exc, "problem", None) or str(exc)
        raise error(shown, [(key, f"override value {show_value(raw)} is not valid YAML: {problem}")]) from None
    return parts, value


def apply_override(data: dict, parts: Sequence[str], value: Any, *, shown: str, text: str,
                   new_section: Callable[[tuple[str, ...]], Any] = lambda path: {},
                   error: ErrorFactory = ConfigError) -> None:
    """Set ``data[p0][p1]... = value``, creating each missing node on the way as ``new_section(path)``
    (``path`` the key parts down to it: a section, or the default list a file left out); list items
    by integer index."""
    node: Any = data
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        where = ".".join(parts[: depth + 1])
        if isinstance(node, dict):
            if last:
                node[part] = value
            else:
                if node.get(part) is None:
                    node[part] = new_section(tuple(parts[: depth + 1]))
                node = node[part]
        elif isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise error(shown, [(where, f"no list item {part} (override {show_value(text)})")])
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        else:
            parent = ".".join(parts[:depth])
            raise error(shown, [(parent, f"is {show_value(node)}, not a mapping, so override {show_value(text)} "
                                 f"cannot set {where}")])


def apply_overrides(data: dict, overrides: Sequence[str], *, shown: str,
                    new_section: Callable[[tuple[str, ...]], Any] = lambda path: {},
                    error: ErrorFactory = ConfigError) -> dict[str, str]:
    """Apply every override in order; returns dotted key -> override text (for error messages)."""
    if isinstance(overrides, str):
        overrides = [overrides]  # a single "k=v" string, not its characters
    applied: dict[str, str] = {}
    for text in overrides:
        parts, value = parse_override(text, shown, error)
        apply_override(data, parts, value, shown=shown, text=text, new_section=new_section, error=error)
        applied[".".join(parts)] = text
    return applied


def blame_overrides(problems: Sequence[tuple[str, str]], applied: dict[str, str]) -> list[tuple[str, str]]:
    """Problems with ``(set by override '...')`` added where an override set the key or its section."""
    out = []
    for key, problem in problems:
        source = [t for k, t in applied.items() if key == k or key.startswith(k + ".") or k.startswith(key + ".")]
        out.append((key, problem + f" (set by override {show_value(source[-1])})" if source else problem))
    return out
