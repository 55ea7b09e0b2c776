"""A run folder keeps a copy of each plug-in file its scenario names, so the folder reruns on its own.

A scenario file may name plug-in files only inside its own folder tree (``config/trust.py``), and a
results folder's ``scenario.yaml`` would otherwise name the original file elsewhere by its absolute
path: ``weaver run RESULTS/scenario.yaml`` refused it. The copy goes to
``plugins/<section>_<key>/<file>.py`` and the saved scenario names it relative to the folder; it is
also the record of the code that ran. Operator plug-ins are left as they are: a file may name only
registered operators. A plug-in file that imports a sibling file of its own is copied alone.
"""

from __future__ import annotations

import copy
import shutil
from pathlib import Path
from typing import Any

from weaver_sandbox.config.trust import PLUGIN_KEYS
from weaver_sandbox.core.plugins import file_target

#: (section, key) of the plug-ins whose files are copied into a run folder (operators: names only).
COPIED_KEYS = tuple(key for key in PLUGIN_KEYS if key[0] != "operator")
PLUGIN_FOLDER = "plugins"


def copy_plugin_files(data: dict[str, Any], folder: Path) -> dict[str, Any]:
    """``data`` (a resolved scenario as a mapping) with each plug-in file target of ``COPIED_KEYS``
    copied into ``folder`` and renamed to the copy's path relative to ``folder``; ``data`` itself is not
    changed. A file that can no longer be read keeps its original target."""
    out = copy.deepcopy(data)
    for section, key in COPIED_KEYS:
        sel = out.get(section)
        if not isinstance(sel, dict):
            continue
        value = sel.get(key)
        found = file_target(value) if isinstance(value, str) else None
        if found is None:
            continue
        source, attr = found
        relative = Path(PLUGIN_FOLDER) / f"{section}_{key}" / source.name
        try:
            (folder / relative).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, folder / relative)
        except OSError:
            continue
        sel[key] = f"{relative.as_posix()}:{attr}"
    return out
