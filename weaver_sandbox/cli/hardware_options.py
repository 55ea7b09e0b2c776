"""The options and input checks the ``weaver hardware`` subcommands share: config, port, baud, dry run,
hold time, output files (``--record``, ``--link``) and the IMU plug-in, each refused in one line (exit 2)."""

from __future__ import annotations

import io
import math
import os
from pathlib import Path

import click
import numpy as np

from weaver_sandbox.cli.common import UserInputError

_CONFIG = click.option("--config", "config_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
                       help="Hardware config YAML (default: weaver_sandbox/hardware/weaver.yaml).")
_PORT = click.option("--port", default=None, help="Serial port (overrides the config), e.g. /dev/ttyUSB0.")
_BAUD = click.option("--baud", type=int, default=None, help="Baud rate (overrides the config).")
_DRY = click.option("--dry-run", is_flag=True, help="Read the servos and show the goals that would be sent; "
                                                    "never enable torque or write a goal.")
_HOLD = click.option("--hold-s", type=float, default=None,
                     help="After a stop with safe_state hold: hold this long (s) before torque off "
                          "(default: until Ctrl-C on a terminal, else 0).")


def _overwrite_option(what: str):
    return click.option("--overwrite", is_flag=True, help=f"Replace an existing {what} file.")


def _seconds(option: str, value: float | None, *, zero_ok: bool = False) -> None:
    """A duration option: a finite number of seconds, > 0 (>= 0 with ``zero_ok``); None (not given) passes."""
    if value is None:
        return
    if not (math.isfinite(value) and (value >= 0.0 if zero_ok else value > 0.0)):
        raise UserInputError(f"{option} must be a finite number of seconds {'>= 0' if zero_ok else '> 0'}, "
                             f"got {value:g}")


def _npz_path(path: Path) -> Path:
    """The file numpy writes for ``path`` (it appends .npz to a name without it)."""
    return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")


def _output_file(option: str, path: Path | None, overwrite: bool) -> Path | None:
    """An output file checked before anything runs (:func:`weaver_sandbox.io.outfile.file_problem`):
    its folder exists and is writable, it is not a folder, and an existing file is replaced only with
    ``--overwrite``."""
    from weaver_sandbox.io.outfile import file_problem, short

    if path is None:
        return None
    path = Path(os.path.expanduser(path))
    problem = file_problem(path, overwrite=overwrite)
    if problem:
        raise UserInputError(f"{option} {short(path)}: {problem}")
    return path


def _write_npz(path: Path, **arrays) -> None:
    """Write ``arrays`` to ``path`` in one rename (an interrupted write leaves no half file)."""
    from weaver_sandbox.io.results import atomic_write_bytes

    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    atomic_write_bytes(path, buffer.getvalue())


def _config(config_path: Path | None, port: str | None, baud: int | None):
    from weaver_sandbox.config.hardware import load_hardware_config

    return load_hardware_config(config_path, port=port, baud_rate=baud)


def _imu(cfg, config_path: Path | None):
    """The configured IMU plug-in, started before the port is opened; a bad one is one line naming the file."""
    from weaver_sandbox.hardware.imu import load_imu

    return load_imu(cfg, "defaults" if config_path is None else str(config_path))
