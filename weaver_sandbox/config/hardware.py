"""Reading a hardware config file: the strict YAML reader and the pydantic-error formatter of this layer
applied to :class:`weaver_sandbox.hardware.config.HardwareConfig`.

It lives in the orchestration layer (not beside the model in ``hardware/``) so that the backend does not
import the configuration readers (ARCHITECTURE.md; import-linter contract "backends import no orchestration").
"""

from __future__ import annotations

from pathlib import Path

from pydantic import ValidationError

from weaver_sandbox.config.errors import format_validation_error
from weaver_sandbox.config.loader import format_problems, read_yaml_mapping
from weaver_sandbox.hardware.config import HardwareConfig, HardwareConfigError


def load_hardware_config(path: str | Path | None = None, **overrides) -> HardwareConfig:
    """Read and validate a hardware config; ``None`` gives the defaults. ``overrides`` replace top-level keys.

    Raises :class:`HardwareConfigError` naming the file, the key and the problem.
    """
    source = "defaults" if path is None else str(path)
    data: dict = {}
    if path is not None:
        data = read_yaml_mapping(path, what="hardware settings", empty_ok=True,
                                 error=lambda file, problems: HardwareConfigError(format_problems(file, problems)))
    data.update({k: v for k, v in overrides.items() if v is not None})
    try:
        return HardwareConfig.model_validate(data)
    except ValidationError as exc:
        raise HardwareConfigError(format_validation_error(source, exc, data, HardwareConfig, limit=1)) from None
