"""``weaver urdf``: an existing --out file is kept unless --overwrite, a missing folder is not created,
an unwritable or garbled path is one line and exit 2 (never a traceback)."""

import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.sim.urdf_gen import generate_urdf

from support.cli import assert_one_line_exit_2


def _urdf(*args):
    return CliRunner().invoke(main, ["urdf", *args])


def _one_line_exit_2(res, *needles):
    assert_one_line_exit_2(res, "--out", *needles)


def test_an_existing_file_is_kept_unless_overwrite(tmp_path):
    precious = tmp_path / "precious.urdf"
    precious.write_text("precious\n")
    _one_line_exit_2(_urdf("--out", str(precious)), "--overwrite")
    assert precious.read_text() == "precious\n"
    res = _urdf("--out", str(precious), "--overwrite")
    assert res.exit_code == 0, res.output
    assert precious.read_text(encoding="utf-8") == generate_urdf()
    assert not [p for p in tmp_path.iterdir() if p.name != "precious.urdf"]  # no temporary file left


def test_an_up_to_date_file_is_left_alone_without_overwrite(tmp_path):
    target = tmp_path / "weaver.urdf"
    assert _urdf("--out", str(target)).exit_code == 0
    before = target.stat().st_mtime_ns
    res = _urdf("--out", str(target))
    assert res.exit_code == 0 and "up to date" in res.output
    assert target.stat().st_mtime_ns == before


def test_check_of_a_non_utf8_file_is_one_line(tmp_path):
    garbage = tmp_path / "garbage.yaml"
    garbage.write_bytes(b"\xff\xfe\x00garbage\x80\x81" * 3)
    _one_line_exit_2(_urdf("--check", "--out", str(garbage)), "UTF-8")
    big = tmp_path / "big.urdf"  # longer than a URDF: differs without reading all of it
    big.write_bytes(b"\xff" * (len(generate_urdf().encode()) + 10))
    assert _urdf("--check", "--out", str(big)).exit_code in (1, 2)


def test_a_missing_folder_is_refused_and_not_created(tmp_path):
    _one_line_exit_2(_urdf("--out", str(tmp_path / "no" / "such" / "w.urdf")), "does not exist")
    assert not (tmp_path / "no").exists()


@pytest.mark.parametrize("where", ["/proc/x.urdf", "/dev/x.urdf"])
def test_a_system_folder_is_refused(where):
    import os

    if not os.path.isdir(os.path.dirname(where)):
        pytest.skip(f"no {os.path.dirname(where)}")
    existed = os.path.lexists(where)
    _one_line_exit_2(_urdf("--out", where))
    assert os.path.lexists(where) == existed


def test_a_name_too_long_is_refused_and_a_long_one_works(tmp_path):
    _one_line_exit_2(_urdf("--out", str(tmp_path / ("u" * 300 + ".urdf"))), "too long")
    long_ok = tmp_path / ("w" * 250 + ".urdf")
    res = _urdf("--out", str(long_ok))
    assert res.exit_code == 0, res.output
    assert long_ok.read_text(encoding="utf-8") == generate_urdf()
