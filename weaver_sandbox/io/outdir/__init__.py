"""The ``--out`` folder of a command: what may be written or replaced there, checked before any run.

A results folder the sandbox completes holds a marker, :data:`MARKER`, that lists every file it wrote
(relative POSIX path -> size in bytes). A folder may be replaced only when it is empty or when that
marker lists everything in it at the size it was written (nothing added or changed since). The
current folder, the home folder and the folders above them are never a results folder.

While a folder is assembled, its staging sibling ``.<name>.partial-*`` holds an owner record,
:data:`OWNER` (pid, host, boot id, process start time); so does the ``.<name>.old-*`` folder an
earlier result is set aside in while it is replaced, and a sweep folder while a sweep writes it. What a
killed process left is thereby told apart from what is in use, and removed (or, an earlier result whose
replacement was cut short, put back) on the next run into the same place.

* :mod:`.records`: marker and owner records.
* :mod:`.checks`: :func:`check_out_dir`, :func:`check_sweep_dir`.
* :mod:`.leftovers`: :func:`clean_stale_partials`, :func:`claimed_folder`, :func:`move_into_place`.

A sweep folder is resumable and is never replaced: it is recognised by its ``design.json``.
"""

from weaver_sandbox.io.outdir.checks import check_out_dir, check_sweep_dir
from weaver_sandbox.io.outdir.leftovers import claim_problem, claimed_folder, clean_stale_partials, move_into_place
from weaver_sandbox.io.outdir.records import (
    MARKER,
    MARKER_FORMAT,
    OWNER,
    OWNER_FORMAT,
    OutDirError,
    Report,
    file_sizes,
    marker_record,
    owner_gone,
    owner_record,
    read_json_object,
    read_marker,
    replace_problem,
    start_ticks,
    write_owner,
)

__all__ = [
    "MARKER", "MARKER_FORMAT", "OWNER", "OWNER_FORMAT", "OutDirError", "Report", "check_out_dir", "check_sweep_dir",
    "claim_problem", "claimed_folder", "clean_stale_partials", "file_sizes", "marker_record", "move_into_place",
    "owner_gone", "owner_record", "read_json_object", "read_marker", "replace_problem", "start_ticks", "write_owner",
]
