"""The CLI turns exactly one class into "bad input, exit 2": core.errors.InputError (D-164).

Every ``except`` handler in ``weaver_sandbox/cli`` (and every ``contextlib.suppress``) that catches
ValueError, Exception, BaseException or everything (a bare ``except:``) must re-raise (a bare
``raise`` in its body: clean up, then let the error go on) or be listed in :data:`ALLOWED` with the
reason it may swallow what it catches. A ValueError caught and turned into UserInputError would make a
bug look like bad input again (issue 25: 18 such sites before the error model).
"""

from __future__ import annotations

import ast
from pathlib import Path

import weaver_sandbox.cli

CLI_DIR = Path(weaver_sandbox.cli.__file__).parent
#: What a handler may not catch without re-raising: the bad-input class's base and everything broader.
BROAD = {"ValueError", "Exception", "BaseException"}

#: (file relative to cli/, enclosing function, caught names) -> why that handler may keep what it catches.
ALLOWED: dict[tuple[str, str, str], str] = {
    ("common.py", "interrupt_exit_status", "ValueError"):
        "the try holds signal.signal() alone, which raises ValueError outside the main thread: SIGTERM is "
        "then left alone; nothing becomes exit 2",
    ("progress.py", "run_name", "ValueError"):
        "the try holds float(tag) alone: a run tag that is not an angle is shown as it is in a progress line",
    ("hardware/drive.py", "drive", "Exception"):
        "servos are powered: the error is kept until torque off is confirmed and reported, then the command "
        "ends with 'stopped by an error: TYPE: TEXT' and exit 1 (never 2); a traceback would hide the "
        "torque report (D-164)",
}


def _caught(node: ast.expr | None) -> set[str]:
    """The exception names an ``except`` clause (or ``suppress(...)`` arguments) names; {'*'} for bare."""
    if node is None:
        return {"*"}
    items = node.elts if isinstance(node, ast.Tuple) else [node]
    return {n.id if isinstance(n, ast.Name) else n.attr if isinstance(n, ast.Attribute) else "?" for n in items}


def _reraises(handler: ast.ExceptHandler) -> bool:
    """A bare ``raise`` anywhere in the handler's own body (not in a function defined inside it)."""
    todo = list(handler.body)
    while todo:
        node = todo.pop()
        if isinstance(node, ast.Raise) and node.exc is None:
            return True
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
            todo.extend(ast.iter_child_nodes(node))
    return False


class _Scan(ast.NodeVisitor):
    """Broad handlers and suppress() calls of one module, each under its innermost enclosing function."""

    def __init__(self, rel: str) -> None:
        self.rel, self.stack, self.found = rel, ["<module>"], []

    def visit_FunctionDef(self, node) -> None:
        self.stack.append(node.name)
        self.generic_visit(node)
        self.stack.pop()

    visit_AsyncFunctionDef = visit_FunctionDef

    def visit_ExceptHandler(self, node: ast.ExceptHandler) -> None:
        self._note(_caught(node.type), node.lineno, _reraises(node))
        self.generic_visit(node)

    def visit_Call(self, node: ast.Call) -> None:
        if getattr(node.func, "attr", getattr(node.func, "id", "")) == "suppress":
            self._note(_caught(ast.Tuple(elts=node.args)), node.lineno, False)
        self.generic_visit(node)

    def _note(self, names: set[str], line: int, reraises: bool) -> None:
        if names & (BROAD | {"*", "?"}):
            self.found.append((self.rel, self.stack[-1], ",".join(sorted(names)), line, reraises))


def broad_handlers(root: Path = CLI_DIR) -> list[tuple[str, str, str, int, bool]]:
    """(file, function, caught names, line, re-raises) of every broad handler and suppress under ``root``."""
    found = []
    for path in sorted(root.rglob("*.py")):
        scan = _Scan(path.relative_to(root).as_posix())
        scan.visit(ast.parse(path.read_text(), str(path)))
        found += scan.found
    return found


def test_no_broad_handler_in_the_cli_swallows_an_error_unless_allowed_with_a_reason():
    bad = [f"{f}:{line} in {fn}() catches {names} and does not re-raise"
           for f, fn, names, line, reraises in broad_handlers()
           if not reraises and (f, fn, names) not in ALLOWED]
    assert not bad, "\n".join(bad) + "\n(catch InputError, re-raise, or add to ALLOWED with the reason)"


def test_every_allowed_handler_still_exists_and_has_a_reason():
    present = {(f, fn, names) for f, fn, names, _, _ in broad_handlers()}
    assert set(ALLOWED) <= present, sorted(set(ALLOWED) - present)
    assert all(len(reason) > 40 for reason in ALLOWED.values())


def test_the_scan_sees_what_it_must_refuse(tmp_path):
    """The scanner itself: a ValueError turned into exit 2, a bare except, a broad suppress and a
    module-level handler are found, a clean-up that re-raises is found as one, an InputError handler
    is not found."""
    (tmp_path / "x.py").write_text(
        "import contextlib\n"
        "def bad(f):\n    try:\n        f()\n    except ValueError as exc:\n        raise UserInputError(str(exc))\n"
        "def bare(f):\n    try:\n        f()\n    except:\n        pass\n"
        "def quiet(f):\n    with contextlib.suppress(Exception):\n        f()\n"
        "def cleanup(f):\n    try:\n        f()\n    except BaseException:\n        print('x')\n        raise\n"
        "def fine(f):\n    try:\n        f()\n    except InputError:\n        pass\n"
        "try:\n    import yaml\nexcept Exception:\n    yaml = None\n")
    found = {(fn, names, reraises) for _, fn, names, _, reraises in broad_handlers(tmp_path)}
    assert found == {("bad", "ValueError", False), ("bare", "*", False), ("quiet", "Exception", False),
                     ("cleanup", "BaseException", True), ("<module>", "Exception", False)}
