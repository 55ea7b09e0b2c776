"""The scenario's ``controller`` section: which leg and posture plug-ins run, with their parameters.

The parameters stay plain dicts (picklable for worker processes), but are checked at load time
against the plug-in's ``Params`` dataclass (:func:`weaver_sandbox.core.params.parse_params`),
so an unknown or mistyped parameter fails with the file and ``controller.leg_params.KEY``. A leg
plug-in in a file of the user's is imported (and its parameters checked) only when the validation
may import files (:func:`weaver_sandbox.config.trust.deferred`): validation alone leaves it unread.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from pydantic import Field, ValidationError, ValidationInfo, field_validator, model_validator
from pydantic_core import InitErrorDetails

from weaver_sandbox.config.errors import allowed_hint
from weaver_sandbox.config.sections import finite_tree
from weaver_sandbox.config.trust import deferred, is_file_plugin
from weaver_sandbox.core.params import StrictModel
from weaver_sandbox.core.plugins import quoted

if TYPE_CHECKING:
    from weaver_sandbox.core.controllers.protocol import ControllerClass


def _error(loc: tuple[str, ...], value: Any, message: str) -> InitErrorDetails:
    return {"type": "value_error", "loc": loc, "input": value, "ctx": {"error": ValueError(message)}}


def _param_errors(params_cls: type, given: Mapping[str, Any], field: str, owner: str) -> list[InitErrorDetails]:
    """Errors of ``given`` against a plug-in's Params dataclass, each at ``(field, key)``."""
    from weaver_sandbox.core.params import param_defaults, parse_params

    allowed = sorted(param_defaults(params_cls))
    errors = []
    for key, value in given.items():
        if key not in allowed:
            hint = allowed_hint(key, allowed)
            errors.append(_error((field, key), value, f"unknown parameter {quoted(key)} of {owner} ({hint})"))
            continue
        try:
            parse_params(params_cls, {key: value}, owner)
        except ValueError as exc:
            errors.append(_error((field, key), value, str(exc).removeprefix(f"{owner}: ")))
    if not errors:
        try:
            parse_params(params_cls, given, owner)
        except ValueError as exc:
            errors.append(_error((field,), dict(given), str(exc)))
    return errors


def _plugin(name: str, kind: str, field: str) -> tuple[ControllerClass | None, list[InitErrorDetails]]:
    """(plug-in class, errors at ``field``) for the controller plug-in ``name`` of ``kind``."""
    from weaver_sandbox.core.controllers import registry

    try:
        cls = registry.load(name)
    except ValueError as exc:
        return None, [_error((field,), name, str(exc))]
    if cls.kind != kind:
        return None, [_error((field,), name, f"{quoted(name)} is a {cls.kind} plug-in, expected a {kind} plug-in")]
    return cls, []


class ControllerSelection(StrictModel):
    """Which controller plug-ins run: leg plug-in ``leg`` (registry name or ``"file.py:Class"``) with
    ``leg_params``; posture plug-in "inclination" (``inclination: true``, with ``inclination_params``)
    or "none". Names and parameters are checked against the controller registry."""

    leg: str = Field("position", min_length=1, description="leg controller plug-in name")
    leg_params: dict[str, Any] = Field(default_factory=dict)
    inclination: bool = False
    inclination_params: dict[str, Any] = Field(default_factory=dict)

    @field_validator("leg")
    @classmethod
    def _not_blank(cls, v: str) -> str:
        if not v.strip():
            raise ValueError("must not be blank")
        return v

    @field_validator("leg_params", "inclination_params")
    @classmethod
    def _finite(cls, v: dict[str, Any]) -> dict[str, Any]:
        finite_tree(v)
        return v

    @property
    def posture(self) -> str:
        """Name of the posture plug-in."""
        return "inclination" if self.inclination else "none"

    @model_validator(mode="after")
    def _plugins_accept_params(self, info: ValidationInfo) -> ControllerSelection:
        leg_cls: ControllerClass | None = None
        errors: list[InitErrorDetails] = []
        if not (deferred(info) and is_file_plugin("controller", self.leg)):
            leg_cls, errors = _plugin(self.leg, "leg", "leg")
        if leg_cls is not None:
            errors += _param_errors(leg_cls.Params, self.leg_params, "leg_params", f"leg plug-in {quoted(self.leg)}")
        if not self.inclination and self.inclination_params:
            errors.append(_error(("inclination_params",), self.inclination_params,
                                 "given but inclination is off (set inclination: true)"))
        else:
            posture_cls, more = _plugin(self.posture, "posture", "inclination")
            errors += more
            if posture_cls is not None:
                errors += _param_errors(posture_cls.Params, self.inclination_params, "inclination_params",
                                        f"posture plug-in {self.posture!r}")
        if errors:
            raise ValidationError.from_exception_data("controller", errors)
        return self
