"""Plug-in registries: names -> ``"module:Class"`` targets, like Gymnasium's env registry.

One :class:`PluginRegistry` per kind of plug-in (controllers, terrain types). A name is looked up in

1. the built-ins and anything added with :meth:`PluginRegistry.register` (target strings; classes are
   imported only when used). A module that registers its plug-ins when imported registers them in
   every process that imports it (worker processes included); :meth:`PluginRegistry.snapshot` and
   :meth:`PluginRegistry.restore` carry run-time registrations of a script into worker processes;
2. entry points of installed packages in the registry's group (``name = "package.module:Class"``),
   read afresh on every lookup;
3. a direct target: ``"package.module:Class"`` or ``"path/to/file.py:Class"`` (relative paths are taken
   from ``base_dir``, else the working directory).

Whatever a lookup finds must be a class (``"os:system"`` is refused by name, not called). This module
trusts its caller: where a target may come from (a file may name plug-in files only in its own folder
tree, module targets only on the command line) is decided by :func:`confine_file_target` and the
config layer (:mod:`weaver_sandbox.config.trust`) before a target reaches a registry.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.metadata
import importlib.util
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any, Generic, TypeVar, cast

from weaver_sandbox.core.errors import MAX_CAUSE_CHARS, InputError, one_line

_TARGET_FORM = "'package.module:Class' or 'file.py:Class'"
#: Most characters of a name or target quoted in an error message.
SHOWN_CHARS = 120


def quoted(text: object) -> str:
    """``repr`` of a name or target for an error message, clipped to :data:`SHOWN_CHARS` (``...``)."""
    return repr(one_line(text, SHOWN_CHARS))


def split_target(target: str) -> tuple[str, str]:
    """(module or file, attribute) of a ``"where:Attr"`` target; InputError if it has not that form."""
    if not isinstance(target, str) or target.count(":") < 1:
        raise InputError(f"plug-in target must look like {_TARGET_FORM}, got {quoted(target)}")
    where, _, attr = target.rpartition(":")
    if not where or not attr.isidentifier():
        raise InputError(f"plug-in target must look like {_TARGET_FORM}, got {quoted(target)}")
    return where, attr


def file_target(target: str) -> tuple[Path, str] | None:
    """(path, class name) if ``target`` is a direct ``"file.py:Class"`` target (a path, not a module), else None."""
    if not isinstance(target, str) or ":" not in target:
        return None
    where, _, attr = target.rpartition(":")
    if where.endswith(".py") or "/" in where or "\\" in where:
        return Path(where), attr
    return None


def absolute_target(target: str, base_dir: str | Path | None = None) -> str:
    """``target`` with a relative file path made absolute against ``base_dir`` (else the working
    directory); names, module targets and absolute paths are returned unchanged."""
    ft = file_target(target)
    if ft is None or ft[0].expanduser().is_absolute():
        return target
    path, attr = ft
    return f"{(Path(base_dir or Path.cwd()) / path).resolve()}:{attr}"


def confine_file_target(target: str, roots: list[Path]) -> str:
    """A ``"file.py:Class"`` target named in a file, made absolute against ``roots[0]`` (the file's
    folder) and checked to lie, symlinks resolved, inside one of ``roots``; InputError otherwise (the
    file is never imported here)."""
    path, attr = file_target(target) or (None, "")
    if path is None:
        raise InputError(f"not a file target: {quoted(target)}")
    if str(path).startswith("~"):
        raise InputError(f"file plug-in {quoted(target)}: '~' is not expanded in files; give a path inside "
                         f"{roots[0]}")
    try:
        resolved = (roots[0] / path).resolve()  # an absolute path stays itself; symlinks are followed
        inside = any(resolved.is_relative_to(root.resolve()) for root in roots)
        found = resolved.is_file()
    except (OSError, ValueError) as exc:
        raise InputError(f"file plug-in {quoted(target)}: unusable path ({type(exc).__name__})") from None
    if not inside:
        raise InputError(f"file plug-in {quoted(target)} is outside {roots[0]} (it resolves to {quoted(resolved)}); "
                         "a file may name plug-in files only in its own folder tree")
    if not found:
        raise InputError(f"file plug-in {quoted(target)}: file not found: {quoted(resolved)}")
    return f"{resolved}:{attr}"


def import_file(path: Path, what: str = "plug-in") -> Any:
    """Import a Python file as a module under a name unique to its absolute path (imported once)."""
    path = path.resolve()
    digest = hashlib.sha1(str(path).encode()).hexdigest()[:10]
    mod_name = f"weaver_user_plugin_{path.stem}_{digest}"
    if mod_name in sys.modules:
        return sys.modules[mod_name]
    spec = importlib.util.spec_from_file_location(mod_name, path)
    if spec is None or spec.loader is None:
        raise InputError(f"cannot import {what} file {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[mod_name] = module  # dataclasses and pickling look the module up here
    try:
        spec.loader.exec_module(module)
    except (Exception, SystemExit) as exc:  # noqa: BLE001 -- a user's file may raise anything; one line
        del sys.modules[mod_name]
        raise InputError(f"{what} file {path} failed to import: {failure_text(exc)}") from None
    return module


def failure_text(exc: BaseException) -> str:
    """``Type: message`` of an exception raised by a user's code, on one line of at most 300 characters."""
    if isinstance(exc, SystemExit):
        return f"it called sys.exit({exc.code!r})"
    return one_line(f"{type(exc).__name__}: {exc}", MAX_CAUSE_CHARS)


def import_target(target: str, base_dir: str | Path | None = None, what: str = "plug-in",
                  shown: str | None = None) -> Any:
    """The object a ``"module:Attr"`` or ``"file.py:Attr"`` target names; InputError naming ``shown``."""
    label = quoted(target if shown is None else shown)
    where, attr = split_target(target)
    if file_target(target) is not None:
        path = Path(where).expanduser()
        if not path.is_absolute():
            path = Path(base_dir or Path.cwd()) / path
        if not path.is_file():
            raise InputError(f"{what} file not found: {path} (from {label})")
        module = import_file(path, what)
    else:
        try:
            module = importlib.import_module(where)
        except ImportError as exc:
            raise InputError(f"cannot import {what} module {where!r} (from {label}): {exc}") from None
        except (Exception, SystemExit) as exc:  # noqa: BLE001 -- the module's own code failed: one line
            raise InputError(f"{what} module {where!r} (from {label}) failed to import: {failure_text(exc)}") from None
    obj = getattr(module, attr, None)
    if obj is None:
        raise InputError(f"{what} {label}: {where} has no attribute {attr!r}")
    return obj


#: What :meth:`PluginRegistry.load` returns: a Protocol describing the plug-in class object (its class
#: attributes and constructor), e.g. :class:`weaver_sandbox.core.controllers.protocol.ControllerClass`.
C = TypeVar("C")


class PluginRegistry(Generic[C]):
    """Names -> targets of one kind of plug-in; ``check(cls, shown)`` validates a loaded class, which is
    then taken to be a ``C`` (the check is what makes it one: it raises InputError otherwise)."""

    def __init__(self, what: str, group: str, builtins: Mapping[str, str],
                 check: Callable[[type, str], None] | None = None) -> None:
        self.what = what
        self.group = group
        self._specs: dict[str, str] = dict(builtins)
        self._builtins = frozenset(builtins)
        self._check = check

    def register(self, name: str, target: str) -> None:
        """Register ``name`` for ``target``. Re-registering the same target is a no-op; a different
        target for a taken name raises ValueError."""
        if not isinstance(name, str) or not name or ":" in name:
            raise ValueError(f"plug-in name must be a non-empty string without ':', got {quoted(name)}")
        split_target(target)
        target = absolute_target(target)  # the name means this file wherever a worker process runs
        old = self._specs.get(name)
        if old is not None and old != target:
            raise ValueError(f"{self.what} {quoted(name)} is already registered as {quoted(old)}")
        self._specs[name] = target

    def entry_points(self) -> dict[str, str]:
        """Names -> targets of installed packages' entry points in :attr:`group`."""
        return {ep.name: ep.value for ep in importlib.metadata.entry_points(group=self.group)}

    def registered(self) -> dict[str, str]:
        """All known names -> targets (built-ins and registrations win over entry points)."""
        out = self.entry_points()
        out.update(self._specs)
        return out

    def specs(self) -> Mapping[str, str]:
        """Read-only view of the registered targets (without entry points)."""
        return MappingProxyType(self._specs)

    def snapshot(self) -> dict[str, str]:
        """The run-time registrations (not the built-ins), to :meth:`restore` in a worker process."""
        return {k: v for k, v in self._specs.items() if k not in self._builtins}

    def restore(self, registrations: Mapping[str, str]) -> None:
        """Register every ``name -> target`` of a :meth:`snapshot`."""
        for name, target in registrations.items():
            self.register(name, target)

    def target(self, name_or_target: str) -> str:
        """The target a registered name or entry point stands for (a direct target: itself)."""
        return self.registered().get(name_or_target, name_or_target)

    def installed(self, name_or_target: str) -> bool:
        """True for a known name and for the target of a built-in, a registration or an entry point."""
        known = self.registered()
        return name_or_target in known or name_or_target in known.values()

    def load(self, name_or_target: str, base_dir: str | Path | None = None) -> C:
        """The plug-in class for a registered name, an entry point or a direct target; InputError if the
        target names anything but a class that passes the registry's check."""
        target = self.target(name_or_target)
        if ":" not in target:
            known = ", ".join(sorted(self.registered()))
            raise InputError(f"unknown {self.what} {quoted(name_or_target)}; available: {known} "
                             f"(or give {_TARGET_FORM})")
        cls = import_target(target, base_dir, self.what, shown=name_or_target)
        if not isinstance(cls, type):
            raise InputError(f"{self.what} {quoted(name_or_target)}: {quoted(target)} is a {type(cls).__name__}, "
                             "not a class")
        if self._check is not None:
            self._check(cls, name_or_target)
        return cast(C, cls)  # the check above verified the attributes C declares
