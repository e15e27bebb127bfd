"""The CLI as a user runs it: subprocesses (no traceback, one-line errors, exit codes), over a
socketcand endpoint bridged to the fake ECU, and in-process on the virtual bus."""
import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from wetclutch import cli, decode, logio

from fake_ecu import FakeEcu, SocketcandBridge

WETCLUTCH = [sys.executable, "-m", "wetclutch.cli"]


def run_cli(*args, env_extra=None, cwd=None, timeout=60):
    env = {k: v for k, v in os.environ.items() if not k.startswith("CAN_")}
    env["MPLBACKEND"] = "Agg"
    env.update(env_extra or {})
    p = subprocess.run(WETCLUTCH + [str(a) for a in args], capture_output=True, text=True,
                       env=env, cwd=cwd, timeout=timeout)
    assert "Traceback" not in p.stderr, p.stderr
    return p


def assert_one_line_error(p, code, *fragments, prefix="wetclutch: error: "):
    assert p.returncode == code, (p.returncode, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith(prefix), lines[0]
    for f in fragments:
        assert f in lines[0], (f, lines[0])


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# ---------------------------------------------------------------------------- error paths
def test_missing_interface(tmp_path):
    p = run_cli("monitor", "--duration", "0.1", env_extra={"HOME": str(tmp_path)}, cwd=tmp_path)
    assert_one_line_error(p, 2, "no CAN interface given", "-i socketcan -c vcan0")


def test_missing_socketcan_channel_explains_vcan():
    p = run_cli("-i", "socketcan", "-c", "wcnope0", "monitor", "--duration", "0.1")
    assert_one_line_error(p, 4, "sudo ip link add dev wcnope0 type vcan",
                          "sudo ip link set up wcnope0")


def test_socketcand_not_running():
    p = run_cli("-i", "socketcand", "-c", "vcan0", "--host", "127.0.0.1", "--port", free_port(),
                "--connect-timeout-s", "0.3", "monitor", "--duration", "0.1")
    assert_one_line_error(p, 4, "cannot connect to socketcand at 127.0.0.1", "is wetclutch-ecu running")


def test_unknown_interface():
    p = run_cli("-i", "nosuchbus", "-c", "x", "monitor")
    assert_one_line_error(p, 2, "unknown python-can interface", "nosuchbus")


def test_no_ecu_on_the_bus():
    p = run_cli("engage", "-i", "virtual", "-c", "alone", "--speed-rpm", "500",
                "--status-timeout-s", "0.3")
    assert_one_line_error(p, 5, "no valid Status frame (0x200) within 0.3 s",
                          "is wetclutch-ecu running")


def test_unreadable_logs(tmp_path):
    bad = tmp_path / "bad.blf"
    bad.write_bytes(b"not a blf" * 10)
    assert_one_line_error(run_cli("decode", bad), 1, f"cannot read log {bad}")
    assert_one_line_error(run_cli("plot", tmp_path / "none.asc"), 1, "no such file")
    trc = tmp_path / "garbage.trc"
    trc.write_text("nonsense\n")
    assert_one_line_error(run_cli("decode", trc), 1, "no CAN frames in it")
    odd = tmp_path / "run.xyz"
    odd.write_text("x")
    assert_one_line_error(run_cli("decode", odd), 1, "unknown format")


def test_unknown_frames(tmp_path):
    dump = tmp_path / "dump.txt"
    dump.write_text("  vcan0  333   [1]  00\n  vcan0  201   [8]  D0 07 00 00 00 00 00 00\n"
                    "  vcan0  333   [1]  01\n")
    p = run_cli("decode", dump, "-o", tmp_path / "out.csv")
    assert p.returncode == 1
    err = p.stderr.strip().splitlines()
    assert err[-1] == ("wetclutch: error: 2 frame(s) with IDs unknown to the DBC: 0x333 x2 "
                       "(--allow-unknown to accept)")
    rows = decode.read_decoded_csv(tmp_path / "out.csv")
    assert rows[0]["SpeedIn_rpm"] == 1000.0                # known frames still decoded
    ok = run_cli("decode", dump, "--allow-unknown")
    assert ok.returncode == 0
    assert "SpeedIn_rpm=1000 rpm" in ok.stdout
    assert "warning: 2 frame(s) with IDs unknown" in ok.stderr


def test_bad_profile_csv(tmp_path):
    prof = tmp_path / "p.csv"
    prof.write_text("t_s,pressure_kPa\n0,100\n0.5,fast\n")
    p = run_cli("-i", "virtual", "engage", "--profile", prof, "--speed-rpm", "100")
    assert_one_line_error(p, 2, f"profile {prof} line 3: 'fast' is not a number")


def test_out_of_range_pressure():
    p = run_cli("-i", "virtual", "send", "--pressure-kpa", "3500", "--duration", "0.1")
    assert_one_line_error(p, 2, "pressure 3500 kPa out of range [0, 3000] kPa")
    p = run_cli("-i", "virtual", "engage", "--profile", "step:-5", "--speed-rpm", "100")
    assert_one_line_error(p, 2, "step pressure -5 kPa out of range")
    p = run_cli("-i", "virtual", "send", "--rig", "spin_up", "--rig-speed-in-rpm", "12000",
                "--duration", "0.1")
    assert_one_line_error(p, 2, "RigSpeedIn_rpm 12000 rpm out of range")


def test_config_limits_and_defaults(tmp_path):
    ini = tmp_path / "ecu.ini"
    ini.write_text("[clutch]\n; the actuator's limit\nmax_pressure_kPa = 500\n[rig]\ntype = inertia_stop\n")
    p = run_cli("-i", "virtual", "engage", "--config", ini, "--profile", "step:800")
    assert_one_line_error(p, 2, "above the ECU's [clutch] max_pressure_kPa 500 kPa")
    p = run_cli("-i", "virtual", "engage", "--config", ini, "--profile", "step:400")
    assert_one_line_error(p, 2, "give --speed-rpm N")
    p = run_cli("-i", "virtual", "engage", "--config", tmp_path / "nope.ini")
    assert_one_line_error(p, 2, "config file not found")
    # keys match case-insensitively, as in wetclutch-ecu
    ini.write_text("[clutch]\nMax_Pressure_KPA = 500\n")
    p = run_cli("-i", "virtual", "engage", "--config", ini, "--profile", "step:800", "--speed-rpm", "100")
    assert_one_line_error(p, 2, "above the ECU's [clutch] max_pressure_kPa 500 kPa")
    # an inline comment is part of the value for wetclutch-ecu (inih): rejected here too
    ini.write_text("[clutch]\nmax_pressure_kPa = 500 ; comment\n")
    p = run_cli("-i", "virtual", "engage", "--config", ini, "--profile", "step:400")
    assert_one_line_error(p, 2, "[clutch] max_pressure_kPa = '500 ; comment' is not a number")


def test_bad_output_names(tmp_path):
    assert_one_line_error(run_cli("-i", "virtual", "log", tmp_path / "x.xyz"), 2,
                          "unknown suffix '.xyz'")
    assert_one_line_error(run_cli("-i", "virtual", "log", tmp_path / "x.mf4"), 2,
                          "asammdf", "use .blf or .asc")
    log = tmp_path / "a.log"
    log.write_text("(1765000000.000000) vcan0 201#D007000000000000\n")
    assert_one_line_error(run_cli("plot", log, "-o", tmp_path / "a.jpg"), 2, "use a .png, .svg")


def test_argument_errors_are_one_line():
    p = run_cli("-i", "virtual", "engage", "--repeat", "0")
    assert_one_line_error(p, 2, "--repeat must be > 0", prefix="wetclutch engage: error: ")
    p = run_cli("frobnicate")
    assert p.returncode == 2 and "invalid choice" in p.stderr


def test_help_lists_every_subcommand():
    p = run_cli("--help")
    assert p.returncode == 0
    for sub in ("engage", "send", "log", "decode", "plot", "monitor"):
        assert sub in p.stdout
    e = run_cli("engage", "--help")
    for flag in ("--config", "--profile", "--speed-rpm", "--timeout-s", "--repeat", "--log",
                 "--plot", "-i INTERFACE", "-c CHANNEL", "--host", "--port"):
        assert flag in e.stdout


# ---------------------------------------------------------------------------- over socketcand
@pytest.fixture
def endpoint(channel):
    with FakeEcu(channel) as ecu, SocketcandBridge(channel) as bridge:
        yield ecu, ["-i", "socketcand", "-c", "vcan0", "--host", "127.0.0.1",
                    "--port", str(bridge.port)]


def test_engage_series_over_socketcand(endpoint, tmp_path):
    _, bus = endpoint
    log, png, res = tmp_path / "run.blf", tmp_path / "run.png", tmp_path / "res.csv"
    p = run_cli(*bus, "engage", "--profile", "step:100", "--speed-rpm", "1000", "--repeat", "2",
                "--pause-s", "0.1", "--log", log, "--plot", png, "--results", res)
    assert p.returncode == 0, p.stderr
    assert p.stdout.count("lock-up time") == 2
    assert "faults seen         none" in p.stdout
    header = [ln for ln in p.stdout.splitlines() if ln.strip().startswith("#")]
    assert header and "lock-up s" in header[0] and "energy J" in header[0]
    assert f"log: {log}" in p.stdout and f"plot: {png}" in p.stdout
    assert png.read_bytes()[:4] == b"\x89PNG"
    frames = logio.read_frames(log)
    ids = {f.arbitration_id for f in frames}
    assert {0x100, 0x110, 0x200, 0x201, 0x210, 0x211} <= ids
    d = decode.decode_frames(frames)
    assert not d.unknown and not d.malformed and not d.rejected   # all E2E frames valid
    lines = res.read_text().splitlines()
    assert lines[0].startswith("lockup_time_s,") and len(lines) == 3


def test_monitor_over_socketcand_spells_out_faults(endpoint):
    _, bus = endpoint
    p = run_cli(*bus, "monitor", "--duration", "0.6")
    assert p.returncode == 0, p.stderr
    assert "faults: FaultCmdTimeout (no valid pressure command), SafeState (ECU applies " \
           "pressure 0)" in p.stdout                         # nobody sends PressureCmd
    assert "ClutchState          OPEN (0)" in p.stdout
    assert "TempBulk_C" in p.stdout and "degC" in p.stdout
    assert "E2E Status:" in p.stdout


def test_send_over_socketcand_reaches_the_ecu(endpoint):
    ecu, bus = endpoint
    p = run_cli(*bus, "send", "--pressure-kpa", "55.5", "--duration", "0.6")
    assert p.returncode == 0, p.stderr
    assert ecu.valid_pressure_frames >= 30
    assert ecu.p_cmd_max == pytest.approx(55.5)
    assert ecu.p_cmd == 0.0                       # the bench commands 0 kPa before it stops
    assert ecu.crc_errors == 0 and ecu.seq_errors == 0
    assert "sent" in p.stderr and "(0 failed)" in p.stderr


@pytest.mark.parametrize("suffix", [".asc", ".blf"])
def test_log_ctrl_c_closes_the_file(endpoint, tmp_path, suffix):
    _, bus = endpoint
    out = tmp_path / f"cap{suffix}"
    env = {k: v for k, v in os.environ.items() if not k.startswith("CAN_")}
    proc = subprocess.Popen(WETCLUTCH + bus + ["log", str(out)], stderr=subprocess.PIPE,
                            text=True, env=env)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and not (out.exists() and out.stat().st_size > 0):
        time.sleep(0.05)
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err
    assert "Traceback" not in err and "stopped by Ctrl-C" in err
    n = int(err.strip().splitlines()[-1].split()[0])
    frames = logio.read_frames(out)
    assert len(frames) == n and n >= 20
    assert sum(1 for f in frames if f.arbitration_id == 0x200) >= 10


def test_decode_and_plot_commands(endpoint, tmp_path):
    _, bus = endpoint
    log = tmp_path / "cap.log"
    p = run_cli(*bus, "log", log, "--duration", "0.5")
    assert p.returncode == 0, p.stderr
    assert log.read_text().startswith("(")
    csv_path = tmp_path / "cap.csv"
    p = run_cli("decode", log, "-o", csv_path)
    assert p.returncode == 0, p.stderr
    assert decode.is_decoded_csv(csv_path)
    p = run_cli("plot", csv_path, "-o", tmp_path / "cap.svg")
    assert p.returncode == 0, p.stderr
    assert "temperature [degC]" in (tmp_path / "cap.svg").read_text()


# ---------------------------------------------------------------------------- in-process
def test_engage_in_process_with_config(channel, ecu, tmp_path, capsys):
    ini = tmp_path / "ecu.ini"
    ini.write_text("[rig]\ntype = inertia_stop\nj_in_kgm2 = 0.05\nspeed_in_rpm = 900\n")
    rc = cli.main(["-i", "virtual", "-c", channel, "engage", "--config", str(ini),
                   "--profile", "ramp:150:0.2", "--plot", str(tmp_path / "e.svg")])
    out = capsys.readouterr().out
    assert rc == 0
    assert "from 900 rpm" in out                      # speed from [rig] speed_in_rpm
    energy_ref = 0.5 * 0.05 * (900 * 3.141592653589793 / 30) ** 2
    assert f"energy 1/2 J w0^2   {energy_ref:.4g} J" in out
    measured = float(next(ln for ln in out.splitlines() if ln.startswith("energy  ")).split()[1])
    assert measured == pytest.approx(energy_ref, rel=0.05)
    assert (tmp_path / "e.svg").exists()


def test_monitor_in_process(channel, ecu, capsys):
    rc = cli.main(["-i", "virtual", "-c", channel, "monitor", "--duration", "0.3"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "Speeds (0x201" in out and "SpeedIn_rpm" in out


def test_engage_ctrl_c_finishes_the_log(endpoint, tmp_path):
    """A run that cannot lock (1 kPa) interrupted by SIGINT: exit 130, no traceback, a
    readable log that holds the frames up to the interrupt."""
    ecu, bus = endpoint
    out = tmp_path / "int.blf"
    env = {k: v for k, v in os.environ.items() if not k.startswith("CAN_")}
    proc = subprocess.Popen(WETCLUTCH + bus + ["engage", "--profile", "step:1", "--speed-rpm",
                                               "500", "--timeout-s", "60", "--log", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and ecu.p_cmd_max < 1.0:   # the apply has begun
        time.sleep(0.05)
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=20)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err
    frames = logio.read_frames(out)
    assert sum(1 for f in frames if f.arbitration_id == 0x100) >= 10
    assert sum(1 for f in frames if f.arbitration_id == 0x200) >= 10


def test_python_can_configuration_is_used(tmp_path):
    """No -i/-c: python-can's environment variables, then ~/.canrc, pick the bus."""
    p = run_cli("monitor", "--duration", "0.2", env_extra={"CAN_INTERFACE": "virtual",
                                                          "CAN_CHANNEL": "from-env",
                                                          "HOME": str(tmp_path)}, cwd=tmp_path)
    assert_one_line_error(p, 5, "no frames received on Virtual bus channel from-env")
    (tmp_path / ".canrc").write_text("[default]\ninterface = virtual\nchannel = from-canrc\n")
    p = run_cli("monitor", "--duration", "0.2", env_extra={"HOME": str(tmp_path)}, cwd=tmp_path)
    assert_one_line_error(p, 5, "no frames received on Virtual bus channel from-canrc")


def test_socketcand_handshake_glued_to_a_frame_is_retried(channel):
    with FakeEcu(channel), SocketcandBridge(channel, spoil_handshakes=2) as bridge:
        p = run_cli("-i", "socketcand", "-c", "vcan0", "--port", bridge.port, "monitor",
                    "--duration", "1.0")
        assert p.returncode == 0, p.stderr
        assert bridge.connections == 3 and bridge.clients == 1
        assert "Status (0x200" in p.stdout
