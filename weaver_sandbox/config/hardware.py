"""Reading a hardware config file: the strict YAML reader and the pydantic-error formatter of this layer
applied to :class:`weaver_sandbox.hardware.config.HardwareConfig`.

It lives in the orchestration layer (not beside the model in ``hardware/``) so that the backend does not
import the configuration readers (ARCHITECTURE.md; import-linter contract "backends import no orchestration").
"""

from __future__ import annotations

from pathlib import Path

from pydantic import ValidationError

from weaver_sandbox.config.errors import validation_problems
from weaver_sandbox.config.loader import read_yaml_mapping
from weaver_sandbox.hardware.config import HardwareConfig, HardwareConfigError


def load_hardware_config(path: str | Path | None = None, **overrides) -> HardwareConfig:
    """Read and validate a hardware config; ``None`` gives the defaults. ``overrides`` replace top-level keys.

    Raises :class:`HardwareConfigError` naming the file, the key and the problem.
    """
    source = "defaults" if path is None else str(path)
    data: dict = {}
    if path is not None:
        data = read_yaml_mapping(path, what="hardware settings", empty_ok=True,
                                 error=lambda file, problems: _error(file, *problems[0]))
    data.update({k: v for k, v in overrides.items() if v is not None})
    try:
        return HardwareConfig.model_validate(data)
    except ValidationError as exc:
        raise _error(source, *validation_problems(exc, data, HardwareConfig)[0]) from None


def _error(file: str, key: str, problem: str) -> HardwareConfigError:
    """The first problem of a hardware config file (the one loader's ``(key, problem)``), as raised."""
    return HardwareConfigError(problem, file=file, key=key)
