"""The README's "Python API" examples run as written, and the output the README quotes for the first is
what it prints (the quoted numbers come from running it, and stay so)."""

from __future__ import annotations

import re
import subprocess
import sys

from support.paths import REPO_ROOT

SECTION = REPO_ROOT.joinpath("README.md").read_text().split("## Python API", 1)[1].split("\n## ", 1)[0]
BLOCKS = re.findall(r"```python\n(.*?)```", SECTION, re.S)


def test_the_first_example_prints_what_the_readme_quotes():
    quoted = re.search(r"prints `([^`]*)` and `([^`]*)`", SECTION)
    assert BLOCKS and quoted, "README's Python API section: an example and its quoted output"
    out = subprocess.run([sys.executable, "-c", BLOCKS[0]], capture_output=True, text=True, timeout=300,
                         cwd=REPO_ROOT)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.splitlines() == [quoted.group(1), quoted.group(2)]


def test_the_gymnasium_example_runs():
    out = subprocess.run([sys.executable, "-c", BLOCKS[1]], capture_output=True, text=True, timeout=300,
                         cwd=REPO_ROOT)
    assert out.returncode == 0, out.stderr[-2000:]
