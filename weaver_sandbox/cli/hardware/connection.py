"""Which bus a ``weaver hardware`` command talks to: ``--config`` (the hardware config YAML), ``--port``
and ``--baud`` overriding it, and the IMU plug-in the config names. A bad config is one line (exit 2)."""

from __future__ import annotations

from pathlib import Path

import click

CONFIG_OPTION = click.option("--config", "config_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
                              help="Hardware config YAML (default: weaver_sandbox/hardware/weaver.yaml).")
PORT_OPTION = click.option("--port", default=None, help="Serial port (overrides the config), e.g. /dev/ttyUSB0.")
BAUD_OPTION = click.option("--baud", type=int, default=None, help="Baud rate (overrides the config).")



def load_config(config_path: Path | None, port: str | None, baud: int | None):
    """The hardware config (``config_path`` or the packaged Weaver template), ``port`` / ``baud`` overriding it."""
    from weaver_sandbox.config.hardware import load_hardware_config

    return load_hardware_config(config_path, port=port, baud_rate=baud)


def load_imu(cfg, config_path: Path | None):
    """The configured IMU plug-in, started before the port is opened; a bad one is one line naming the file."""
    from weaver_sandbox.hardware import imu

    return imu.load_imu(cfg, "defaults" if config_path is None else str(config_path))
