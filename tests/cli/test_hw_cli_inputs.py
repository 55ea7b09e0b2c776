"""Bad input to ``weaver hardware`` and ``weaver servo-bench``: one line on stderr, exit 2, before any
work starts; a user's file or folder is never replaced without --overwrite."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.config.hardware import load_hardware_config
from weaver_sandbox.hardware.config import HardwareConfigError
from weaver_sandbox.hardware.emulator.faults import parse_fault


def invoke(*args):
    return CliRunner().invoke(main, list(args))


def assert_refused(res, *words):
    assert res.exit_code == 2, (res.exit_code, res.output)
    assert "Traceback" not in res.output and res.exception is None or isinstance(res.exception, SystemExit)
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert len(lines) == 1, res.output
    for w in words:
        assert w in lines[0], (w, lines[0])


# --- 1. output files: never replaced without --overwrite, parent folder checked up front ----------


@pytest.mark.parametrize("option", ["--record", "--link"])
def test_emulate_refuses_an_existing_output_file(tmp_path, option):
    precious = tmp_path / "precious.npz"
    precious.write_text("precious\n", encoding="utf-8")
    res = invoke("hardware", "emulate", "--duration", "0.5", "--physics", "flat", option, str(precious))
    assert_refused(res, option, str(precious), "exists", "--overwrite")
    assert precious.read_text(encoding="utf-8") == "precious\n"


@pytest.mark.parametrize("option", ["--record", "--link"])
def test_emulate_refuses_an_output_file_in_a_missing_folder(tmp_path, option):
    target = tmp_path / "nodir" / "x.npz"
    res = invoke("hardware", "emulate", "--duration", "0.5", "--physics", "flat", option, str(target))
    assert_refused(res, option, "nodir", "does not exist")


def test_emulate_refuses_a_record_that_is_a_folder(tmp_path):
    res = invoke("hardware", "emulate", "--duration", "0.5", "--physics", "flat", "--record", str(tmp_path))
    assert res.exit_code == 2 and "Traceback" not in res.output


def test_run_refuses_an_existing_record_file_before_opening_the_port(tmp_path):
    precious = tmp_path / "precious2.npz"
    precious.write_text("precious\n", encoding="utf-8")
    res = invoke("hardware", "run", "--dry-run", "--controller", "position", "--port", str(tmp_path / "no_tty"),
                 "--duration", "0.5", "--ramp-s", "0.5", "--record", str(precious))
    assert_refused(res, "--record", str(precious), "exists", "--overwrite")
    assert precious.read_text(encoding="utf-8") == "precious\n"


def test_run_refuses_a_record_in_a_missing_folder(tmp_path):
    res = invoke("hardware", "run", "--dry-run", "--controller", "position", "--port", str(tmp_path / "no_tty"),
                 "--duration", "0.5", "--ramp-s", "0.5", "--record", str(tmp_path / "nodir" / "x.npz"))
    assert_refused(res, "--record", "nodir", "does not exist")


def test_run_with_overwrite_gets_past_the_record_check(tmp_path):
    precious = tmp_path / "old.npz"
    precious.write_text("old\n", encoding="utf-8")
    res = invoke("hardware", "run", "--dry-run", "--controller", "position", "--port", str(tmp_path / "no_tty"),
                 "--duration", "0.5", "--ramp-s", "0.5", "--record", str(precious), "--overwrite")
    assert res.exit_code == 1 and "cannot open" in res.output  # the port, checked after the inputs


# --- 2. and 3. servo-bench --out ---------------------------------------------------------------


def test_servo_bench_refuses_a_folder_with_user_files(tmp_path):
    out = tmp_path / "sbdir"
    out.mkdir()
    for name in ("summary.json", "servo_endurance.png", "keep.txt"):
        (out / name).write_text("mine\n", encoding="utf-8")
    res = invoke("servo-bench", "--out", str(out), "--endurance-s", "10")
    assert_refused(res, "--out", "weaver never deletes what it did not write")
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt", "servo_endurance.png", "summary.json"]
    assert all((out / n).read_text(encoding="utf-8") == "mine\n" for n in ("summary.json", "keep.txt"))


def test_servo_bench_result_is_marked_and_replaced_only_with_overwrite(tmp_path):
    out = tmp_path / "sb"
    res = invoke("servo-bench", "--out", str(out), "--endurance-s", "10")
    assert res.exit_code == 0, res.output
    assert (out / "summary.json").is_file() and (out / "weaver-result.json").is_file()
    assert json.loads((out / "summary.json").read_text(encoding="utf-8"))
    res = invoke("servo-bench", "--out", str(out), "--endurance-s", "10")
    assert_refused(res, "--out", "--overwrite")
    res = invoke("servo-bench", "--out", str(out), "--endurance-s", "10", "--overwrite")
    assert res.exit_code == 0, res.output


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "5", "1e9"])
def test_servo_bench_refuses_a_bad_endurance(tmp_path, value):
    res = invoke("servo-bench", "--out", str(tmp_path / "o_sb"), "--endurance-s", value)
    assert res.exit_code == 2 and "--endurance-s" in res.output and "Traceback" not in res.output
    assert not (tmp_path / "o_sb").exists()


# --- 4. emulate: --seed, --fault, --duration ---------------------------------------------------


@pytest.mark.parametrize("args, words", [
    (["--seed", "-1"], ["--seed"]),
    (["--fault", "overheat:11=1e400"], ["--fault", "finite"]),
    (["--fault", "voltage:11=inf"], ["--fault", "finite"]),
    (["--fault", "missing:999"], ["--fault", "999"]),
    (["--fault", "missing:9"], ["--fault", "not configured"]),
    (["--fault", "slow:11=-5"], ["--fault"]),
    (["--fault", "slow:11=nan"], ["--fault", "finite"]),
    (["--fault", "missing:all@-1"], ["--fault", "@"]),
    (["--fault", "missing:all@nan"], ["--fault", "finite"]),
    (["--fault", "no_reply:11=2"], ["--fault"]),
    (["--fault", "overheat:11=300"], ["--fault"]),
    (["--fault", "hw_error:11=-1"], ["--fault"]),
    (["--fault", "wrong_model:11=1.5"], ["--fault"]),
    (["--duration", "nan"], ["--duration"]),
    (["--duration", "-1"], ["--duration"]),
    (["--duration", "0"], ["--duration"]),
    (["--duration", "inf"], ["--duration"]),
    (["--plant-rate-hz", "nan", "--physics", "flat"], ["--plant-rate-hz"]),
])
def test_emulate_refuses_bad_values(args, words):
    res = invoke("hardware", "emulate", *(["--duration", "0.5"] if "--duration" not in args else []), *args)
    assert_refused(res, *words)


def test_parse_fault_accepts_good_values():
    assert parse_fault("missing:all@0.5").after_s == 0.5
    assert parse_fault("slow:11=0").value == 0.0
    assert parse_fault("overheat:11=80").value == 80.0
    assert parse_fault("hw_error:11=overload").value is not None


# --- 5. run --dry-run: non-finite and out-of-range values ----------------------------------------


@pytest.mark.parametrize("args, option", [
    (["--forward-mps", "nan"], "--forward-mps"),
    (["--forward-mps", "inf"], "--forward-mps"),
    (["--duration", "nan"], "--duration"),
    (["--duration", "inf"], "--duration"),
    (["--ramp-s", "nan"], "--ramp-s"),
    (["--hold-s", "-1"], "--hold-s"),
    (["--hold-s", "nan"], "--hold-s"),
])
def test_run_refuses_bad_numbers_before_opening_the_port(tmp_path, args, option):
    base = {"--duration": "0.5", "--ramp-s": "0.5"}
    for k in args[::2]:
        base.pop(k, None)
    extra = [x for kv in base.items() for x in kv]
    res = invoke("hardware", "run", "--dry-run", "--controller", "position", "--port", str(tmp_path / "no_tty"),
                 *extra, *args)
    assert_refused(res, option)


@pytest.mark.parametrize("args, option", [
    (["--duration", "nan"], "--duration"),
    (["--ramp-s", "nan"], "--ramp-s"),
    (["--hold-s", "nan"], "--hold-s"),
    (["--hold-s", "-1"], "--hold-s"),
])
def test_stand_refuses_bad_numbers(tmp_path, args, option):
    res = invoke("hardware", "stand", "--dry-run", "--port", str(tmp_path / "no_tty"), *args)
    assert_refused(res, option)


# --- 6. hardware config: IMU plug-in and non-finite numbers --------------------------------------


@pytest.mark.parametrize("imu", [
    "{plugin: 'os:system'}",
    "{plugin: 'nonexist_mod:Imu'}",
    "{plugin: 'x.py:Imu'}",
    "{plugin: 'weaver_sandbox.hardware.emulator.link:LinkImu', options: {bogus: 1}}",
    "{plugin: 'weaver_sandbox.hardware.emulator.link:LinkImu', options: {path: /nonexistent/link.bin}}",
])
@pytest.mark.parametrize("command", ["stand", "run"])
def test_a_bad_imu_plugin_is_one_line_naming_the_config(tmp_path, imu, command):
    cfg = tmp_path / "hw.yaml"
    cfg.write_text(f"imu: {imu}\n", encoding="utf-8")
    args = ["--controller", "position"] if command == "run" else []
    res = invoke("hardware", command, *args, "--dry-run", "--config", str(cfg), "--port", str(tmp_path / "no_tty"),
                 "--duration", "0.5", "--ramp-s", "0.5")
    assert_refused(res, str(cfg), "imu.")


@pytest.mark.parametrize("text, key", [
    ("servo_types: {MX-64: {model_number: 311, k_c_nm_per_a: .inf}}\n", "k_c_nm_per_a"),
    ("servo_types: {MX-64: {model_number: 311, k_c_nm_per_a: .nan}}\n", "k_c_nm_per_a"),
    ("temperature_limits_c: [60, .inf]\n", "temperature_limits_c"),
    ("voltage_limits_v: [.nan, 16]\n", "voltage_limits_v"),
    ("joint_limits_deg: {coxa_t: [-10, .nan]}\n", "joint_limits_deg"),
])
def test_non_finite_numbers_in_the_hardware_config_are_refused(tmp_path, text, key):
    cfg = tmp_path / "hw.yaml"
    cfg.write_text(text, encoding="utf-8")
    with pytest.raises(HardwareConfigError, match=key) as info:
        load_hardware_config(cfg)
    assert str(cfg) in str(info.value) and "\n" not in str(info.value)
    res = invoke("hardware", "ping", "--config", str(cfg))
    assert_refused(res, str(cfg), key)


def test_emulate_writes_new_files_and_replaces_them_only_with_overwrite(tmp_path):
    rec, link = tmp_path / "truth.npz", tmp_path / "sim.link"
    args = ["hardware", "emulate", "--duration", "0.5", "--physics", "flat", "--record", str(rec), "--link", str(link)]
    res = invoke(*args)
    assert res.exit_code == 0, res.output
    assert rec.stat().st_size > 0 and link.stat().st_size == 64
    assert_refused(invoke(*args), "exists", "--overwrite")
    res = invoke(*args, "--overwrite")
    assert res.exit_code == 0, res.output
    assert "real_time_factor" in np.load(rec).files


def test_emulate_refuses_physics_only_options_without_physics(tmp_path):
    assert_refused(invoke("hardware", "emulate", "--duration", "0.5", "--record", str(tmp_path / "r.npz")),
                   "--record", "--physics")
    assert not (tmp_path / "r.npz").exists()
