"""One tutorial file, two ways to run it: a script (``python tutorials/NN_x.py --out DIR [--quick]``,
headless, figures as PNG files) or a Jupyter notebook (the same file opened through jupytext: figures
inline, no command line).

A tutorial is a jupytext percent file (``# %%`` cells). Its cell tagged ``parameters`` sets ``ARGV``,
the command line a notebook runs with (``[]``: the script's defaults); :func:`tutorial_args` parses
``sys.argv`` in a script and ``ARGV`` in a notebook, with the same argparse parser, so both accept the
same options. :func:`headless_unless_notebook` picks the Agg backend for a script only, and
:func:`show` writes a figure to its PNG and, in a notebook, also shows it in the cell's output.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

import matplotlib
from matplotlib.figure import Figure

from weaver_sandbox.viz.output import PathLike, save_figure


def in_notebook() -> bool:
    """True inside a Jupyter kernel (an IPython shell with a kernel attached), False in a script or a
    plain IPython terminal."""
    try:
        from IPython import get_ipython
    except ImportError:  # IPython is not installed: certainly no kernel
        return False
    shell = get_ipython()
    return shell is not None and getattr(shell, "kernel", None) is not None


def headless_unless_notebook() -> None:
    """Select matplotlib's Agg backend (draw into files, never open a window) unless running in a notebook,
    whose inline backend shows the figures. Call before importing ``matplotlib.pyplot``."""
    if not in_notebook():
        matplotlib.use("Agg")


def tutorial_args(parser: argparse.ArgumentParser, argv: Sequence[str] = ()) -> argparse.Namespace:
    """The tutorial's options: ``parser`` applied to the command line in a script, to ``argv`` (the
    notebook's ``ARGV`` parameter) in a notebook, where the kernel's own command line means nothing."""
    return parser.parse_args(list(argv) if in_notebook() else None)


def show(fig: Figure, path: PathLike, *, dpi: int = 110) -> Path:
    """Write ``fig`` to ``path`` as PNG (``dpi`` dots per inch); in a notebook also display it in the
    cell's output. A pyplot figure is closed afterwards (no window, no second inline copy, no memory
    kept); one made without pyplot is left to the garbage collector."""
    written = save_figure(fig, path, dpi=dpi)
    if in_notebook():
        from IPython.display import display

        display(fig)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return written
