"""One way to declare a parameter, and the one strict validation of it.

A parameter is a field whose annotation states its type, its bounds (``annotated_types``: ``Gt``,
``Ge``, ``Lt``, ``Le``, ``Interval``) and a :class:`Param` (unit and description), once::

    c_virt_n_per_m: Annotated[float, Gt(0), Param("N/m", "virtual stiffness c")] = 600.0

The same field declaration serves both containers: a plug-in's ``Params`` (a stdlib frozen dataclass,
so a plug-in needs no pydantic) and a file section (a :class:`StrictModel`, for checks across fields).
Both are validated by pydantic under :data:`STRICT`; the scenario-key reference and the ``weaver
controllers`` listing are generated from :func:`param_specs`.

Ints for floats: strict mode accepts an int where a float is declared (``800`` for 800.0 N/m) and
nothing else (no strings for numbers, no bools for numbers, no NaN or inf). A YAML list where a tuple
is declared is taken as that tuple (:data:`FloatPair`, and :func:`parse_params` for Params tuples).
These two are the only coercions.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping
from functools import cache
from typing import Annotated, Any, Literal, NamedTuple

import annotated_types as at
from pydantic import BaseModel, BeforeValidator, ConfigDict, TypeAdapter, ValidationError

from weaver_sandbox.core.errors import InputError

#: The strict settings of every model and every parameter (declared once).
STRICT = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True)


class StrictModel(BaseModel):
    """Base of every file model: unknown keys, coercions, NaN/inf and mutation are refused."""

    model_config = STRICT


def _list_as_tuple(value: Any) -> Any:
    return tuple(value) if isinstance(value, list) else value


#: A (low, high) pair of numbers, written as a two-element YAML list.
FloatPair = Annotated[tuple[float, float], BeforeValidator(_list_as_tuple)]


@dataclasses.dataclass(frozen=True)
class Param:
    """A parameter's unit (SI, or ``deg`` at the user's edge; ``-`` for a pure number) and description."""

    unit: str = "-"
    description: str = ""


class ParamSpec(NamedTuple):
    """One declared parameter, as the reference and the listings show it."""

    name: str
    type: str
    default: Any  #: ``...`` for a required key
    bounds: str
    unit: str
    description: str


_BOUND_TYPES = (at.Gt, at.Ge, at.Lt, at.Le, at.Interval)


def _bounds(metadata: typing.Iterable[Any]) -> dict[str, Any]:
    """``{"gt"|"ge"|"lt"|"le": value}`` of the annotated_types bounds in ``metadata``."""
    out: dict[str, Any] = {}
    for m in metadata:
        if isinstance(m, _BOUND_TYPES):
            for key in ("gt", "ge", "lt", "le"):
                value = getattr(m, key, None)
                if value is not None:
                    out[key] = value
    return out


def bounds_text(metadata: typing.Iterable[Any]) -> str:
    """``"in [0, 1]"``, ``"> 0"``, ``">= 0"``... of the declared bounds, ``""`` if none."""
    b = _bounds(metadata)
    lo = ("(", b["gt"]) if "gt" in b else ("[", b["ge"]) if "ge" in b else None
    hi = (")", b["lt"]) if "lt" in b else ("]", b["le"]) if "le" in b else None
    if lo and hi:
        return f"in {lo[0]}{lo[1]:g}, {hi[1]:g}{hi[0]}"
    if lo:
        return f"{'>' if lo[0] == '(' else '>='} {lo[1]:g}"
    if hi:
        return f"{'<' if hi[0] == ')' else '<='} {hi[1]:g}"
    return ""


def _split(annotation: Any) -> tuple[Any, list[Any]]:
    """(bare type, metadata) of a possibly ``Annotated`` annotation (nested Annotated flattened)."""
    metadata: list[Any] = []
    while typing.get_origin(annotation) is typing.Annotated:
        metadata = list(annotation.__metadata__) + metadata
        annotation = annotation.__origin__
    return annotation, metadata


def type_text(tp: Any) -> str:
    """A short readable name of a type: ``number``, ``number or null``, ``'up' | 'down'``..."""
    tp, _ = _split(tp)
    origin = typing.get_origin(tp)
    if origin is Literal:
        return " | ".join(repr(a) for a in typing.get_args(tp))
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        text = " or ".join(type_text(a) for a in args)
        return f"{text} or null" if len(args) < len(typing.get_args(tp)) else text
    if origin is tuple:
        return f"list of {type_text(typing.get_args(tp)[0])}"
    names = {float: "number", int: "integer", bool: "true/false", str: "string"}
    return names.get(tp, getattr(tp, "__name__", str(tp)))


def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls, include_extras=True)


def param_specs(cls: type) -> list[ParamSpec]:
    """The declared parameters of a Params dataclass or a pydantic model, in declaration order."""
    rows = []
    if isinstance(cls, type) and issubclass(cls, BaseModel):
        for name, info in cls.model_fields.items():
            default = ... if info.is_required() else info.get_default(call_default_factory=True)
            meta = next((m for m in info.metadata if isinstance(m, Param)), None)
            desc = (meta.description if meta and meta.description else info.description) or ""
            rows.append(ParamSpec(name, type_text(info.annotation), default, bounds_text(info.metadata),
                                  meta.unit if meta else "", desc))
        return rows
    hints = _hints(cls)
    for name, value in param_defaults(cls).items():
        _, metadata = _split(hints[name])
        meta = next((m for m in metadata if isinstance(m, Param)), Param(unit=""))
        rows.append(ParamSpec(name, type_text(hints[name]), value, bounds_text(metadata), meta.unit, meta.description))
    return rows


def param_defaults(params_cls: type) -> dict[str, Any]:
    """``{name: default}`` of a Params dataclass (None where a field has no default)."""
    out = {}
    for f in dataclasses.fields(params_cls):
        if f.default is not dataclasses.MISSING:
            out[f.name] = f.default
        elif f.default_factory is not dataclasses.MISSING:
            out[f.name] = f.default_factory()
        else:
            out[f.name] = None
    return out


@cache
def _adapters(params_cls: type) -> dict[str, tuple[TypeAdapter, Any]]:
    """``{field: (strict adapter, annotation)}`` of a Params dataclass (built once per class)."""
    return {name: (TypeAdapter(tp, config=STRICT), tp) for name, tp in _hints(params_cls).items()
            if name in {f.name for f in dataclasses.fields(params_cls) if f.init}}


_EXPECTED = {"float_type": "a number", "int_type": "an integer", "bool_type": "true or false",
             "string_type": "a string", "tuple_type": "a list of numbers", "finite_number": "a finite number"}


def _problem(key: str, value: Any, annotation: Any, error: ValidationError) -> str:
    """One line naming ``key`` and what its declaration asks for."""
    kinds = {e["type"] for e in error.errors()}
    bare, metadata = _split(annotation)
    if kinds & {"greater_than", "greater_than_equal", "less_than", "less_than_equal"}:
        return f"{key} must be {bounds_text(metadata)}, got {value!r}"
    if "literal_error" in kinds:
        choices = next((typing.get_args(a) for a in [bare, *typing.get_args(bare)] if typing.get_origin(a) is Literal),
                       ())
        return f"{key} must be one of {choices}, got {value!r}"
    expected = next((_EXPECTED[k] for k in kinds if k in _EXPECTED), "of type " + type_text(annotation))
    if type(None) in typing.get_args(bare) and expected != "a finite number":
        expected += " or null"
    return f"parameter {key!r} must be {expected}, got {value!r}"


def check_declared(params: Any) -> None:
    """Check every field of a Params dataclass instance against its declaration (call it from
    ``__post_init__``, so a Params built directly is checked too); ValueError naming the first bad key."""
    params_cls: type = type(params)
    for key, (adapter, annotation) in _adapters(params_cls).items():
        value = getattr(params, key)
        try:
            adapter.validate_python(value)
        except ValidationError as exc:
            raise ValueError(_problem(key, value, annotation, exc)) from None


def parse_params(params_cls: type, given: Mapping[str, Any] | Any | None, owner: str) -> Any:
    """Validate ``given`` (a mapping, an instance of ``params_cls`` or None) into ``params_cls``.

    Each key is checked against its declaration (strict type, bounds, choices); then the dataclass is
    built, so its ``__post_init__`` checks what involves several fields. Any failure of a value raises
    one :class:`~weaver_sandbox.core.errors.InputError` ``"<owner>: <problem>"`` naming the key (bad
    input by definition: a Params check refusing a value; D-163); a ``params_cls`` that is no dataclass
    is the caller's bug (TypeError)."""
    if not dataclasses.is_dataclass(params_cls):
        raise TypeError(f"{owner}: Params must be a dataclass, got {params_cls!r}")
    if given is None:
        given = {}
    if isinstance(given, params_cls):
        return given
    if not isinstance(given, Mapping):
        raise InputError(f"{owner}: parameters must be a mapping of name -> value, got {type(given).__name__}")
    adapters = _adapters(params_cls)
    kwargs = {}
    for key, value in given.items():
        if key not in adapters:
            allowed = ", ".join(sorted(adapters)) or "none"
            raise InputError(f"{owner}: unknown parameter {key!r} (allowed: {allowed})")
        adapter, annotation = adapters[key]
        try:
            kwargs[key] = adapter.validate_python(tuple(value) if isinstance(value, list) else value)
        except ValidationError as exc:
            raise InputError(f"{owner}: {_problem(key, value, annotation, exc)}") from None
    try:
        return params_cls(**kwargs)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{owner}: {exc}") from None
