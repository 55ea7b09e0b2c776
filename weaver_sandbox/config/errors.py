"""The one formatter of pydantic validation errors for every config file the sandbox reads.

:func:`validation_problems` turns a ``ValidationError`` into ``(dotted key, problem)`` pairs worded for
the file's author: bounds as ``must be <= 60 (got 75)``, an unknown key with a did-you-mean and the
allowed keys of its section, wrong types as ``must be a number (got 'steep')``. Pass the pairs to
:class:`weaver_sandbox.config.loader.ConfigError` (or a subclass), or use :func:`format_validation_error`
for one line ``SOURCE: KEY: PROBLEM (and N more problem(s))``. Every part is bounded: key parts are
clipped to :data:`MAX_KEY_CHARS`, values are shown clipped (``show_value``), problems to 400 characters.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from pydantic import BaseModel, ValidationError

from weaver_sandbox.config.loader import MAX_PROBLEMS, format_problems, show_value
from weaver_sandbox.core.errors import one_line

#: Finds the model class of a section whose class depends on its content (``(field_annotation,
#: node) -> model class or None``), e.g. the scenario's terrain section, selected by its ``type``.
SectionModel = Callable[[Any, Any], "type[BaseModel] | None"]

_BOUNDS = {"less_than_equal": ("<=", "le"), "less_than": ("<", "lt"),
           "greater_than_equal": (">=", "ge"), "greater_than": (">", "gt")}
_SIMPLE = {"float_type": "a number", "int_type": "an integer", "string_type": "a string",
           "bool_type": "true or false", "list_type": "a list"}
_FIXED = {"missing": "required key missing", "string_too_short": "must not be empty"}
#: Longest key part shown in a message, and longest unknown word a did-you-mean is looked up for.
MAX_KEY_CHARS = 60
MAX_HINT_WORD = 100


def clip_key(part: str) -> str:
    """One part of a dotted key, clipped to :data:`MAX_KEY_CHARS` characters (``...``)."""
    return one_line(part, MAX_KEY_CHARS)


def allowed_hint(word: str, allowed: Sequence[str], limit: int = 120) -> str:
    """``did you mean 'x'? allowed: a, b, ...`` for an unknown ``word`` (the list clipped to ``limit``
    characters); a name that starts with ``word`` is preferred over a merely similar one."""
    if len(word) > MAX_HINT_WORD:  # nothing allowed is that long; difflib would take minutes on megabytes
        prefixed, close = [], []
    else:
        prefixed = [a for a in allowed if a.startswith(word)]
        close = prefixed[:1] or difflib.get_close_matches(word, list(allowed), n=1, cutoff=0.5)
    hint = f"did you mean {close[0]!r}? " if close else ""
    listed = ", ".join(allowed) or "none"
    return hint + "allowed: " + (listed if len(listed) <= limit else listed[: limit - 4].rsplit(", ", 1)[0] + ", ...")


def _field_model(annotation: Any, node: Any, section_model: SectionModel | None) -> type[BaseModel] | None:
    if section_model is not None:
        found = section_model(annotation, node)
        if found is not None:
            return found
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return None


def model_at(root: type[BaseModel], keys: Sequence[str], data: Any,
             section_model: SectionModel | None = None) -> type[BaseModel] | None:
    """The pydantic model class validating the mapping at dotted ``keys`` of ``data`` (None if none)."""
    model: type[BaseModel] | None = root
    node = data
    for key in keys:
        if model is None or key not in model.model_fields:
            return None
        node = node.get(key) if isinstance(node, Mapping) else None
        model = _field_model(model.model_fields[key].annotation, node, section_model)
    return model


class _Context:
    """What the wording of one error may need: the root model, the data and the section resolver."""

    def __init__(self, root: type[BaseModel], data: Any, section_model: SectionModel | None) -> None:
        self.root, self.data, self.section_model = root, data, section_model

    def model(self, keys: Sequence[str]) -> type[BaseModel] | None:
        return model_at(self.root, keys, self.data, self.section_model)

    def unknown_key(self, keys: list[str]) -> str:
        model = self.model(keys[:-1])
        allowed = sorted(model.model_fields) if model is not None else []
        return f"unknown key ({allowed_hint(keys[-1], allowed, limit=400)})" if allowed else "unknown key"

    def length(self, kind: str, keys: list[str], ctx: Mapping[str, Any]) -> str:
        model = self.model(keys[:-1])
        field = model.model_fields.get(keys[-1]) if model is not None and keys else None
        meta = getattr(field, "metadata", ())
        lo = next((m.min_length for m in meta if hasattr(m, "min_length")), None)
        hi = next((m.max_length for m in meta if hasattr(m, "max_length")), None)
        lo, hi = ctx.get("min_length", lo), ctx.get("max_length", hi)
        want = f"exactly {lo}" if lo == hi else (f"at least {lo}" if kind == "too_short" else f"at most {hi}")
        return f"must have {want} items (got {ctx.get('actual_length')})"


def describe_error(error: Mapping[str, Any], keys: list[str], context: _Context) -> str:
    """One pydantic error (an item of ``ValidationError.errors()``) at ``keys`` -> problem text."""
    kind, ctx, got = error["type"], error.get("ctx") or {}, error.get("input")
    if kind in _BOUNDS:
        op, name = _BOUNDS[kind]
        return f"must be {op} {show_value(ctx[name])} (got {show_value(got)})"
    if kind in _FIXED:
        return _FIXED[kind]
    if kind == "extra_forbidden":
        return context.unknown_key(keys)
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return f"must be a mapping (got {show_value(got)})"
    if kind == "finite_number":
        return f"must be a finite number (got {show_value(got)})"
    if kind in ("too_short", "too_long"):
        return context.length(kind, keys, ctx)
    if kind == "string_too_long":
        return f"must be at most {ctx.get('max_length')} characters (got {len(got) if isinstance(got, str) else '?'})"
    if kind in _SIMPLE:
        shown = repr(got) if isinstance(got, float) else show_value(got)  # 850.0, not 850, for "an integer"
        return f"must be {_SIMPLE[kind]} (got {shown})"
    if kind == "literal_error":
        return f"must be one of {ctx.get('expected')} (got {show_value(got)})"
    if kind == "string_pattern_mismatch":
        return f"must use only letters, digits, '_', '-', '.' (got {show_value(got)})"
    if kind == "value_error":
        return str(error["msg"]).removeprefix("Value error, ")
    msg = str(error["msg"])
    return f"{msg[:1].lower()}{msg[1:]} (got {show_value(got)})"


def validation_problems(exc: ValidationError, data: Any, root: type[BaseModel],
                        section_model: SectionModel | None = None) -> list[tuple[str, str]]:
    """``(dotted key, problem)`` for every error of ``exc`` raised validating ``data`` with ``root``."""
    context = _Context(root, data, section_model)
    problems = []
    for error in exc.errors():
        keys = [str(p) for p in error["loc"] if not str(p).startswith("function-")]
        problems.append((".".join(clip_key(k) for k in keys), describe_error(error, keys, context)))
    return problems


def format_validation_error(source: str, exc: ValidationError, data: Any, root: type[BaseModel],
                            limit: int = MAX_PROBLEMS, section_model: SectionModel | None = None) -> str:
    """One line ``SOURCE: KEY: PROBLEM[; ...] (and N more problem(s))`` (``limit=1``: the first only)."""
    return format_problems(source, validation_problems(exc, data, root, section_model), limit)
