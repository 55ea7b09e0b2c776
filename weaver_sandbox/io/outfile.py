"""The one check of a single output file a command writes (a video, a URDF, an emulator recording).

:func:`file_problem` says, before anything runs, why a file may not be written at a path -- or None:
a folder in /dev, /proc or /sys (pseudo files), a parent folder that does not exist (it is never
created) or is not a folder, a name longer than the file system allows, an existing folder, device or
link, an existing file without ``overwrite``, a folder this process cannot write in (a probe file is
created and removed). Results *folders* follow :mod:`weaver_sandbox.io.outdir` instead.
"""

from __future__ import annotations

import os
from pathlib import Path

from weaver_sandbox.core.errors import one_line

#: Folders of pseudo files: nothing is ever written there.
SYSTEM_DIRS = ("/dev", "/proc", "/sys")
#: What an existing file's refusal suggests unless a caller says better.
REPLACE_HINT = "pass --overwrite to replace it, or choose another name"


def short(path, keep: int = 100) -> str:
    """``path`` for a one-line message: a long one keeps its start and end around '...'."""
    return one_line(os.fspath(path), keep)


def file_problem(path: Path, *, overwrite: bool, exists_hint: str = REPLACE_HINT,
                 probe_name: str | None = None) -> str | None:
    """Why a file may not be written at ``path`` (see the module docstring), or None.

    ``exists_hint`` follows "exists; " when a file is there and ``overwrite`` is off; ``probe_name``
    names the probe file made in the folder to test that it is writable (default: a hidden name
    derived from ``path`` and this process).
    """
    path = Path(path)
    parent = Path(os.path.abspath(path)).parent
    real_parent = Path(os.path.realpath(parent))
    for base in SYSTEM_DIRS:
        if real_parent == Path(base) or Path(base) in real_parent.parents:
            return f"is in {base}, a system folder of pseudo files; write to an ordinary folder"
    if not parent.is_dir():
        what = "is not a folder" if os.path.lexists(parent) else "does not exist"
        return f"folder {short(parent)} {what}; create it first"
    name_max = os.pathconf(parent, "PC_NAME_MAX") if hasattr(os, "pathconf") else 255
    if len(os.fsencode(path.name)) > name_max:
        return f"file name is too long ({len(os.fsencode(path.name))} bytes, at most {name_max})"
    if os.path.lexists(path):
        if path.is_symlink() or not path.is_file():
            return "exists and is not a regular file (a folder, device or link); name a new file"
        if not overwrite:
            return f"exists; {exists_hint}"
    default_probe = f".{os.fsencode(path.name)[:100].decode(errors='ignore')}.{os.getpid()}.probe"
    return _unwritable(parent, probe_name or default_probe)


def _unwritable(folder: Path, probe_name: str) -> str | None:
    """Why no file can be created in ``folder`` (tried with a probe file, removed at once), or None."""
    probe = folder / probe_name
    try:
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    except FileExistsError:
        return None  # a probe of this process is already there: the folder is writable
    except OSError as exc:
        return f"cannot write in {short(folder)}: {exc.strerror or exc}"
    os.close(fd)
    os.unlink(probe)
    return None
