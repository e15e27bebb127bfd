"""Bad input files for decode and plot: each is one clear line on stderr and exit 2, never a
traceback or a message about Python internals, and a log cut short is never a silent success."""
import os
import subprocess
import sys

import can
import pytest

CLI = [sys.executable, "-m", "wetclutch.cli"]
INTERNALS = ("Traceback", "codec can't decode", "unpack", "object has no attribute",
             "Exception ignored", "field limit", "arange", "KeyError", "internal error")


def run(*args):
    env = {k: v for k, v in os.environ.items() if not k.startswith("CAN_")}
    env["MPLBACKEND"] = "Agg"
    return subprocess.run(CLI + [str(a) for a in args], capture_output=True, text=True,
                          env=env, timeout=60)


def assert_clear(p, *fragments):
    assert p.returncode == 2, (p.returncode, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    for bad in INTERNALS:
        assert bad not in p.stderr, p.stderr
    for f in fragments:
        assert f in lines[0], (f, lines[0])


HEADER = "timestamp,arbitration_id,message,e2e,Torque_Nm,Slip_rpm,Mu,ClutchState\n"


def test_plot_csv_without_a_timestamp_column(tmp_path):
    f = tmp_path / "nots.csv"
    f.write_text("arbitration_id,message,e2e,Torque_Nm\n0x200,Status,OK,1\n")
    assert_clear(run("plot", f, "-o", tmp_path / "o.png"), "neither a decoded CSV",
                 "no column timestamp")


def test_plot_csv_with_invalid_utf8(tmp_path):
    f = tmp_path / "bad.csv"
    f.write_bytes(HEADER.encode() + b"1.0,0x200,Status,OK,1,2,0.1,\xff\xfe\n")
    assert_clear(run("plot", f, "-o", tmp_path / "o.png"), "line 2: not UTF-8 text (byte 0xFF)")


def test_plot_csv_with_an_overlong_field(tmp_path):
    f = tmp_path / "long.csv"
    f.write_text(HEADER + "1.0,0x200,Status,OK," + "1" * 200000 + ",1,0.1,1\n")
    assert_clear(run("plot", f, "-o", tmp_path / "o.png"), "line 2: a field longer than")


@pytest.mark.parametrize("row, fragment", [
    ("1.0,0x200,Status,OK,1e308,1e308,1e308,1", "Torque_Nm = 1e+308 outside its DBC range"),
    ("1e308,0x200,Status,OK,1,1,0.1,1", "timestamp 1e+308 s is not a time"),
    ("1.0,0x200,Status,OK,inf,1,0.1,1", "is not finite"),
])
def test_plot_csv_with_values_no_frame_can_hold(tmp_path, row, fragment):
    f = tmp_path / "huge.csv"
    f.write_text(HEADER + "".join(row.replace("1.0,", f"{1.0 + i * 0.01},", 1) + "\n"
                                  for i in range(20)))
    assert_clear(run("plot", f, "-o", tmp_path / "o.png"), fragment)


def _log(path, n=383):
    with can.Logger(str(path)) as w:
        for i in range(n):
            w.on_message_received(can.Message(timestamp=1765000000.0 + i * 0.01,
                                              arbitration_id=0x201, is_extended_id=False,
                                              data=bytes([0xD0, 7, 0, 0, 0, 0, 0, 0]),
                                              channel=0))
    return path.read_bytes()


@pytest.mark.parametrize("cut", [0.5, 0.99])
def test_a_truncated_blf_is_an_error_not_a_success(tmp_path, cut):
    data = _log(tmp_path / "full.blf")
    f = tmp_path / "cut.blf"
    f.write_bytes(data[:int(len(data) * cut)])
    p = run("decode", f, "-o", tmp_path / "o.csv")
    assert_clear(p, "truncated: its header gives")
    assert "decoded" not in p.stderr


@pytest.mark.parametrize("suffix", [".asc", ".trc", ".csv", ".log"])
def test_a_text_log_cut_mid_line_is_an_error(tmp_path, suffix):
    data = _log(tmp_path / f"full{suffix}", n=50)
    f = tmp_path / f"cut{suffix}"
    f.write_bytes(data[:data.rindex(b"\n") - 7])        # the last line half written
    assert_clear(run("decode", f, "-o", tmp_path / "o.csv"), "truncated: its last line")


@pytest.mark.parametrize("name, data, fragment", [
    ("junk.asc", b"\xc7Agarbage\n", "line 1: not UTF-8 text (byte 0xC7); not a Vector ASC log"),
    ("nul.trc", b";$FILEVERSION=1.1\n\x00\x01\n", "line 2: a NUL byte"),
    ("junk.db", b"x" * 3000, "not a python-can SQLite log (sqlite: file is not a database)"),
    ("junk.asc.gz", b"\xbd\xed" * 100, "not gzip data despite its .gz suffix"),
    ("other.csv", b"a,b,c\n1,2,3\n", "not a python-can CSV log"),
])
def test_decode_errors_name_the_format_not_python(tmp_path, name, data, fragment):
    f = tmp_path / name
    f.write_bytes(data)
    assert_clear(run("decode", f, "-o", tmp_path / "o.csv"), fragment)


def test_a_truncated_gzip_log(tmp_path):
    data = _log(tmp_path / "full.asc.gz", n=200)
    f = tmp_path / "cut.asc.gz"
    f.write_bytes(data[:len(data) // 2])
    assert_clear(run("decode", f, "-o", tmp_path / "o.csv"), "truncated gzip data")


def test_a_broken_mf4(tmp_path):
    data = _log(tmp_path / "full.mf4", n=100)
    f = tmp_path / "cut.mf4"
    f.write_bytes(data[:len(data) // 2])
    assert_clear(run("decode", f, "-o", tmp_path / "o.csv"), "not a valid ASAM MDF4 file")
