"""The docs hold together: every relative markdown link resolves, every cited design ID exists.

Checked without network, in well under a second:

* every relative link ``[text](path)`` / ``[text](path#anchor)`` / ``[text](#anchor)`` in README.md,
  ARCHITECTURE.md, tutorials/*.md and docs/**/*.md names an existing file, and its ``#anchor`` a heading
  of that markdown file (GitHub's anchor rule);
* every design ID ``D-NNN`` cited anywhere in the repository (code, docs, tests, scenarios) is defined in
  docs/design/, every ID is defined exactly once, its status is ``current`` or ``superseded by D-xxx``
  of an existing ID, and docs/design/README.md indexes every ID with its status.
"""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

from support.paths import REPO_ROOT

DESIGN = REPO_ROOT / "docs" / "design"

LINK = re.compile(r"!?\[(?:[^\]\[]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
FENCE = re.compile(r"^\s*(```|~~~)")
INLINE_CODE = re.compile(r"`[^`\n]*`")
HEADING = re.compile(r"^#{1,6}\s+(.*?)\s*#*\s*$")
ID = re.compile(r"\bD-\d{3}\b")
DEFINITION = re.compile(r"^## (D-\d{3}): (.+)$")
STATUS = re.compile(r"^Status: (current|superseded by (D-\d{3}))$")


def markdown_files() -> list[Path]:
    """The markdown files whose links are checked."""
    files = [REPO_ROOT / "README.md", REPO_ROOT / "ARCHITECTURE.md"]
    files += sorted((REPO_ROOT / "tutorials").glob("*.md"))
    files += sorted((REPO_ROOT / "docs").rglob("*.md"))
    return [f for f in files if f.is_file()]


def prose_lines(text: str, keep_code: bool = False) -> list[str]:
    """The lines outside fenced code blocks (blank inside them), inline code removed unless keep_code."""
    out: list[str] = []
    fenced = False
    for line in text.splitlines():
        if FENCE.match(line):
            fenced = not fenced
            continue
        out.append("" if fenced else line if keep_code else INLINE_CODE.sub("", line))
    return out


def github_anchor(heading: str) -> str:
    """The anchor GitHub gives a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link in a heading keeps its text
    text = text.replace("`", "").strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(path: Path, cache: dict[Path, set[str]]) -> set[str]:
    """Every heading anchor of a markdown file (a repeated heading gets -1, -2, ... as on GitHub)."""
    if path not in cache:
        seen: dict[str, int] = {}
        found: set[str] = set()
        for line in prose_lines(path.read_text(encoding="utf-8"), keep_code=True):
            m = HEADING.match(line)
            if not m:
                continue
            slug = github_anchor(m.group(1))
            n = seen.get(slug, 0)
            seen[slug] = n + 1
            found.add(slug if n == 0 else f"{slug}-{n}")
        cache[path] = found
    return cache[path]


def broken_links() -> list[str]:
    """One line per relative link that does not resolve: file:line: target (why)."""
    problems: list[str] = []
    cache: dict[Path, set[str]] = {}
    for md in markdown_files():
        text = md.read_text(encoding="utf-8")
        # inline code is blanked per line, so a link inside backticks is not a link
        for lineno, line in enumerate(prose_lines(text), 1):
            for m in LINK.finditer(line):
                target = m.group(1)
                if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I) or target.startswith("//"):
                    continue  # a URL (http:, mailto:, ...): not checked, no network
                path_part, _, anchor = target.partition("#")
                dest = md if not path_part else (md.parent / path_part).resolve()
                where = f"{md.relative_to(REPO_ROOT)}:{lineno}: {target}"
                if not dest.exists():
                    problems.append(f"{where} (no such file)")
                elif anchor and dest.suffix == ".md" and anchor.lower() not in anchors(dest, cache):
                    problems.append(f"{where} (no such heading)")
    return problems


def design_entries() -> list[tuple[str, str, str, str]]:
    """(ID, title, status, file name) of every entry in docs/design/*.md, in file order."""
    entries: list[tuple[str, str, str, str]] = []
    for md in sorted(DESIGN.glob("*.md")):
        if md.name == "README.md":
            continue
        lines = md.read_text(encoding="utf-8").splitlines()
        for i, line in enumerate(lines):
            m = DEFINITION.match(line)
            if m:
                status = next((t for t in lines[i + 1:i + 4] if t.startswith("Status:")), "")
                entries.append((m.group(1), m.group(2), status, md.name))
    return entries


def repository_files() -> list[Path]:
    """The tracked text files of the repository (git ls-files), the design record's own files excluded."""
    out = subprocess.run(["git", "ls-files"], cwd=REPO_ROOT, capture_output=True, text=True, check=True).stdout
    skip = {".png", ".jpg", ".gif", ".mp4", ".pdf", ".npz", ".npy", ".stl", ".csv", ".json"}
    files = []
    for name in out.splitlines():
        path = REPO_ROOT / name
        if path.suffix in skip or not path.is_file() or path.parent == DESIGN:
            continue
        files.append(path)
    return files


def test_every_relative_link_resolves() -> None:
    problems = broken_links()
    assert not problems, "broken links:\n" + "\n".join(problems)


def test_every_design_id_is_defined_once_with_a_valid_status() -> None:
    entries = design_entries()
    assert entries, "docs/design/ defines no entry"
    ids = [e[0] for e in entries]
    repeated = sorted({i for i in ids if ids.count(i) > 1})
    assert not repeated, f"defined more than once: {repeated}"
    for did, _title, status, name in entries:
        m = STATUS.match(status)
        assert m, f"{name}: {did}: status must be 'current' or 'superseded by D-xxx', got {status!r}"
        if m.group(2):
            assert m.group(2) in ids and m.group(2) != did, f"{name}: {did}: superseded by unknown {m.group(2)}"


def test_the_index_lists_every_id_with_its_status() -> None:
    index = (DESIGN / "README.md").read_text(encoding="utf-8")
    rows = {}
    for line in index.splitlines():
        m = re.match(r"^\| \[(D-\d{3})\]\([^)]*\) \| .* \| (current|superseded by D-\d{3}) \| ([\w.-]+) \|$", line)
        if m:
            assert m.group(1) not in rows, f"index lists {m.group(1)} twice"
            rows[m.group(1)] = (m.group(2), m.group(3))
    for did, _title, status, name in design_entries():
        assert did in rows, f"docs/design/README.md does not index {did}"
        assert rows[did] == (status.removeprefix("Status: "), name), f"index row of {did} disagrees with {name}"
    assert set(rows) == {e[0] for e in design_entries()}, "the index lists an ID that no file defines"


def test_every_cited_design_id_exists() -> None:
    defined = {e[0] for e in design_entries()}
    problems = []
    for path in repository_files():
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        unknown = sorted(set(ID.findall(text)) - defined)
        if unknown:
            problems.append(f"{path.relative_to(REPO_ROOT)}: {', '.join(unknown)}")
    assert not problems, "design IDs cited but not defined in docs/design/:\n" + "\n".join(problems)
