"""Where the sandbox's data files are: the built-in scenarios, the generated URDF and the example sweeps.

In a source checkout (and an editable install) they are the repository's top-level ``scenarios/``,
``urdf/`` and ``sweeps/`` folders; a wheel carries the same files as package data under
``weaver_sandbox/assets/<folder>/`` (setup.py maps the three folders to subpackages of this one).
One rule decides which: the packaged folder when it exists, else the checkout's.
"""

from __future__ import annotations

import re
from pathlib import Path

_HERE = Path(__file__).resolve().parent
#: The repository root of a source checkout (two levels above this package).
CHECKOUT_ROOT = _HERE.parents[1]
#: A built-in name: letters, digits, ``_`` and ``-`` only (no suffix, no folder).
BUILTIN_NAME = re.compile(r"[A-Za-z0-9_\-]+")


def data_dir(folder: str) -> Path:
    """The folder ``scenarios``, ``urdf`` or ``sweeps``: packaged copy if installed from a wheel, else the
    checkout's top-level folder."""
    packaged = _HERE / folder
    return packaged if packaged.is_dir() else CHECKOUT_ROOT / folder


def is_builtin_name(text: str) -> bool:
    """True for a bare built-in name such as ``flat`` (not a path, no suffix)."""
    return BUILTIN_NAME.fullmatch(text) is not None


SCENARIO_DIR = data_dir("scenarios")
SWEEP_DIR = data_dir("sweeps")
#: The generated URDF (``weaver urdf``).
DEFAULT_URDF = data_dir("urdf") / "weaver.urdf"
