"""The operator registry (entry-point group ``weaver_sandbox.operators``) and its builder."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from weaver_sandbox.core.errors import InputError
from weaver_sandbox.core.operators.protocol import Operator, OperatorClass
from weaver_sandbox.core.params import parse_params
from weaver_sandbox.core.plugins import PluginRegistry


def _check_class(cls: type, shown: str) -> None:
    if getattr(cls, "kind", None) != "operator" or not hasattr(cls, "Params"):
        raise InputError(f"operator plug-in {shown!r}: class {cls.__name__} must set kind = 'operator' "
                         "and define a Params dataclass")


#: The operator plug-ins: built-ins plus whatever is registered at import time.
REGISTRY: PluginRegistry[OperatorClass] = PluginRegistry(
    "operator plug-in",
    "weaver_sandbox.operators",
    {
        "none": "weaver_sandbox.core.operators.steering:PassThrough",
        "heading": "weaver_sandbox.core.operators.steering:HeadingOperator",
        "course": "weaver_sandbox.core.operators.steering:CourseOperator",
    },
    _check_class,
)


def make_operator(name: str, params: Mapping[str, Any] | None = None) -> Operator:
    """Build operator ``name`` with validated ``params`` (unknown key -> ValueError naming it)."""
    cls = REGISTRY.load(name)
    return cls(parse_params(cls.Params, params, owner=f"operator {name!r}"))
