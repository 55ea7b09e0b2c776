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
import sys
from collections.abc import Sequence
from pathlib import Path

import matplotlib
from matplotlib.figure import Figure

from weaver_sandbox.viz.output import PathLike, save_figure

_inline_ready = False  # the inline figure formatters are set up in this kernel


def in_notebook() -> bool:
    """True inside a Jupyter kernel (an IPython shell with a kernel attached), False in a script or a
    plain IPython terminal. Costs nothing in a script: a kernel has imported IPython before any user code."""
    ipython = sys.modules.get("IPython")
    if ipython is None:
        return False
    shell = ipython.get_ipython()
    return shell is not None and getattr(shell, "kernel", None) is not None


def inline_figures() -> None:
    """In a notebook, make a returned :class:`~matplotlib.figure.Figure` render as an image, also one made
    without pyplot (``%matplotlib inline``, once per kernel); outside a notebook nothing. Without this a
    kernel that has not yet drawn through pyplot shows such a Figure as the text ``<Figure size ...>``."""
    global _inline_ready
    if _inline_ready or not in_notebook():
        return
    sys.modules["IPython"].get_ipython().run_line_magic("matplotlib", "inline")
    _inline_ready = True


def headless_unless_notebook() -> None:
    """Select matplotlib's Agg backend (draw into files, never open a window) unless running in a notebook,
    whose inline backend shows the figures. Call before importing ``matplotlib.pyplot``."""
    if in_notebook():
        inline_figures()
    else:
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

        inline_figures()
        display(fig)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return written
