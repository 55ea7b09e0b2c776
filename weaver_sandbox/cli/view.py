"""``weaver view RESULTS_FOLDER``: replay a recorded run in 3D in the browser (one self-contained HTML file).

The page (:mod:`weaver_sandbox.viz.viewer`, D-180) needs no network and no server: open it from disk.
Its one output file follows the sandbox's rule (:func:`weaver_sandbox.io.outfile.file_problem`): an
existing file is replaced only with ``--overwrite``. Written into the results folder itself (the
default), the page is added to the folder's marker, so a later ``weaver run --out`` may replace the
folder (D-063: weaver deletes only what it wrote).
"""

from __future__ import annotations

import os
import webbrowser
from pathlib import Path

import click

from weaver_sandbox.cli.common import UserInputError
from weaver_sandbox.io.outfile import file_problem, short


def _record_in_marker(folder: Path, page: Path) -> None:
    """Add ``page`` (a file directly in the results ``folder``) to the folder's marker, if it has one."""
    from weaver_sandbox.io.outdir.records import MARKER, read_marker
    from weaver_sandbox.io.results import atomic_write_json

    marker = read_marker(folder)
    if marker is None or page.parent.resolve() != folder.resolve():
        return
    marker["files"] = dict(sorted({**marker["files"], page.name: page.stat().st_size}.items()))
    atomic_write_json(folder / MARKER, marker)


@click.command()
@click.argument("results_folder", type=click.Path(path_type=Path, file_okay=True, dir_okay=True))
@click.option("--out", "out", type=click.Path(path_type=Path, dir_okay=False), default=None,
              help="HTML file to write [default: RESULTS_FOLDER/view.html].")
@click.option("--overwrite", is_flag=True, help="Replace an existing --out file.")
@click.option("--fps", type=click.FloatRange(1.0, 240.0), default=30.0, show_default=True,
              help="Frames per second kept from the recording (a 38 Hz recording keeps every row up to 38).")
@click.option("--open", "open_browser", is_flag=True, help="Open the page in the default web browser.")
def view(results_folder: Path, out: Path | None, overwrite: bool, fps: float, open_browser: bool) -> None:
    """Replay a recorded run of RESULTS_FOLDER (from `weaver run --out`) in 3D in the browser.

    Writes one HTML file that works offline: the robot from the URDF posed by the recorded body pose and
    joint angles, the terrain regenerated from the scenario's seed, feet coloured by contact, the body
    path, a time slider with play, and body height, roll/pitch, servo power and the feet on the ground
    plotted beside it. Needs the view extra (pip install -e '.[view]').
    """
    from weaver_sandbox.io.results import atomic_write_text
    from weaver_sandbox.viz.viewer import PAGE_NAME, page_html, replay_data

    out = out if out is not None else results_folder / PAGE_NAME
    problem = file_problem(out, overwrite=overwrite)
    if problem is not None and results_folder.is_dir():
        raise UserInputError(f"--out {short(out)}: {problem}")
    html = page_html(replay_data(results_folder, fps=fps))  # a bad folder: one line from here, exit 2
    if problem is not None:
        raise UserInputError(f"--out {short(out)}: {problem}")
    if not overwrite and os.path.lexists(out):
        raise UserInputError(f"--out {short(out)}: appeared while the page was made and was kept; pass --overwrite")
    atomic_write_text(out, html)
    _record_in_marker(results_folder, out)
    click.echo(f"view written to {out} ({len(html.encode('utf-8')) / 1e6:.1f} MB); open it in a browser")
    if open_browser:
        webbrowser.open(out.resolve().as_uri())
