"""Checks shared by the CLI's bad-input tests."""

from __future__ import annotations


def assert_one_line_exit_2(res, option: str, *needles: str) -> str:
    """``res`` (a click ``Result``) exited 2 with no traceback and exactly one stderr line, under 400
    characters, naming ``option`` and every needle; returns that line."""
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output and not isinstance(res.exception, (OSError, ValueError)), res.output
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and option in lines[0] and len(lines[0]) < 400, res.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]
