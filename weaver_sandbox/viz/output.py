"""Where a figure goes: back to the caller as a :class:`~matplotlib.figure.Figure` (a notebook shows it
inline) or into a PNG file, written atomically. Every plot function of :mod:`weaver_sandbox.viz` ends with
:func:`figure_or_png`, so each draws in one place and saving is one thin step."""

from __future__ import annotations

import os
from pathlib import Path

from matplotlib.figure import Figure

#: A file path as the plot functions accept it.
PathLike = str | os.PathLike[str]


def save_figure(fig: Figure, path: PathLike, *, dpi: int = 120) -> Path:
    """Write ``fig`` as PNG (``dpi`` dots per inch) to ``path`` atomically (temporary file in the same folder,
    then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        fig.savefig(tmp, format="png", dpi=dpi)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def figure_or_png(fig: Figure, path: PathLike | None, *, dpi: int = 120) -> Figure | Path:
    """The last step of every plot function: ``fig`` itself when ``path`` is None (a notebook shows a
    returned Figure inline; a script may change or save it), else ``fig`` written to ``path`` as PNG
    (:func:`save_figure`) and that path. A :class:`~matplotlib.figure.Figure` made without pyplot needs no
    closing: it is freed with its last reference."""
    if path is not None:
        return save_figure(fig, path, dpi=dpi)
    from weaver_sandbox.viz.notebook import inline_figures

    inline_figures()  # in a notebook: render it as an image, not as "<Figure size ...>"
    return fig
