"""Every tutorial runs, headless as a script or inline as a notebook, and writes the figures it promises.

A tutorial is one source, ``tutorials/NN_x.py`` in jupytext's percent format: ``python
tutorials/NN_x.py --out DIR [--quick]`` runs it as a script; jupytext turns the same file into a notebook
whose ``parameters`` cell sets ``ARGV``, the command line a notebook runs with (``viz.notebook``).
Each tutorial runs once here, in its quick variant where it has one (``--quick``: every step, shorter
runs; the test checks the steps, not the numbers): as a notebook (jupytext -> nbformat -> nbclient, a
python3 kernel) except the ones in ``SCRIPT_RUNS``, which keep the command-line path tested (``--out``
alone, and ``--out`` with ``--quick`` in a script that starts worker processes). Either way it must write
as many PNGs into the folder it is given as tutorials/README.md says; a notebook must also show at least
one figure inline (an ``image/png`` output).
"""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from support.paths import REPO_ROOT

TUTORIALS = sorted((REPO_ROOT / "tutorials").glob("[0-9][0-9]_*.py"))
QUICK = {p.stem for p in TUTORIALS if '"--quick"' in p.read_text()}  # add_argument("--quick", ...)
REALTIME = {"09_hardware_dry_run"}  # drives an emulated servo bus paced by the wall clock
#: Run as scripts (the argparse path): 01 with --out only; 07 with --out and --quick, and it starts `weaver compare`'s
#: worker processes, which re-import the script (multiprocessing's spawn). The rest as notebooks.
SCRIPT_RUNS = {"01_kinematics", "07_your_own_controller"}
#: An in-process `weaver compare` with worker processes: its code cells must not run when a worker re-imports the file.
STARTS_WORKERS = re.compile(r'"compare".*"--workers"', re.S)
README = (REPO_ROOT / "tutorials" / "README.md").read_text()
#: tutorial file -> the figures it writes into its --out folder, from tutorials/README.md's "figures" column.
ROW = re.compile(r"^\| \d\d \| `(\d\d_\w+\.py)`.*\| (\d+)[^|]*\| [^|]* \|$", re.M)  # ... | figures | time |
FIGURES = {name: int(n) for name, n in ROW.findall(README)}
PARAMETERS = re.compile(r'^# %% tags=\["parameters"\]\nARGV: list\[str\] = \[\]', re.M)


def argv(script: Path, out: Path) -> list[str]:
    """The tutorial's command line in the tests: its output folder, and --quick where it has it."""
    return ["--out", str(out)] + (["--quick"] if script.stem in QUICK else [])


def params(names):
    return [pytest.param(p, id=p.stem, marks=[pytest.mark.realtime] if p.stem in REALTIME else [])
            for p in TUTORIALS if p.stem in names]


@pytest.mark.slow
@pytest.mark.parametrize("script", params(SCRIPT_RUNS))
def test_tutorial_runs_as_a_headless_script(script, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, str(script), *argv(script, tmp_path)], env=env, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert len(list(tmp_path.glob("*.png"))) == FIGURES[script.name], "tutorials/README.md gives another count"


def notebook(script: Path, args: list[str]):
    """The tutorial as an nbformat notebook (jupytext), with a cell after its parameters cell setting ARGV."""
    import jupytext
    import nbformat

    nb = jupytext.read(script, fmt="py:percent")
    at = next(i for i, c in enumerate(nb.cells) if "parameters" in c.metadata.get("tags", []))
    nb.cells.insert(at + 1, nbformat.v4.new_code_cell(f"ARGV = {args!r}  # injected by tests/repo/test_tutorials.py"))
    return nb


@pytest.mark.slow
@pytest.mark.parametrize("script", params({p.stem for p in TUTORIALS} - SCRIPT_RUNS))
def test_tutorial_runs_as_a_notebook(script, tmp_path):
    pytest.importorskip("ipykernel")
    from nbclient import NotebookClient

    nb = notebook(script, argv(script, tmp_path))
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}  # the kernel's own inline backend
    # The kernel starts in the tutorials folder, as Jupyter starts a notebook's kernel in the notebook's folder.
    NotebookClient(nb, kernel_name="python3", timeout=300,
                   resources={"metadata": {"path": str(script.parent)}}).execute(env=env)
    assert len(list(tmp_path.glob("*.png"))) == FIGURES[script.name], "tutorials/README.md gives another count"
    shown = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
             if "image/png" in o.get("data", {})]
    assert shown, f"{script.name} as a notebook showed no figure inline"


@pytest.mark.parametrize("script", TUTORIALS, ids=[p.stem for p in TUTORIALS])
def test_tutorial_is_one_source_for_script_and_notebook(script):
    """Percent format: prose in markdown cells, one ARGV parameters cell, no backend forced on a notebook."""
    jupytext = pytest.importorskip("jupytext")
    text = script.read_text()
    assert len(PARAMETERS.findall(text)) == 1, f"{script.name}: no (or more than one) ARGV parameters cell"
    assert 'matplotlib.use("Agg")' not in text, f"{script.name} forces Agg: use viz.notebook.headless_unless_notebook"
    nb = jupytext.read(script, fmt="py:percent")
    assert nb.cells[0].cell_type == "markdown" and nb.cells[0].source.startswith("# Tutorial "), script.name
    assert sum(c.cell_type == "markdown" for c in nb.cells) >= 3, f"{script.name}: its prose is not in markdown cells"
    if STARTS_WORKERS.search(text):  # spawn re-imports the script in each worker: its steps must stay guarded
        at = next(i for i, c in enumerate(nb.cells) if "parameters" in c.metadata.get("tags", []))
        steps = [c for c in nb.cells[at + 1:] if c.cell_type == "code"]
        assert steps and all(c.source.startswith('if __name__ == "__main__"') for c in steps), script.name


def test_tutorials_readme_counts_the_tutorials():
    """tutorials/README.md's table has one row per tutorial script, and its prose says how many there are."""
    rows = re.findall(r"^\| (\d\d) \| `(\d\d_\w+\.py)`", README, re.M)
    assert [name for _, name in rows] == [p.name for p in TUTORIALS]
    assert sorted(FIGURES) == [p.name for p in TUTORIALS], "every row names its number of figures"
    words = {"ten": 10, "eleven": 11, "twelve": 12, "nine": 9}
    said = re.search(r"^(\w+) tutorials, each one Python file", README, re.M)
    assert said and words.get(said.group(1).lower()) == len(TUTORIALS), said
