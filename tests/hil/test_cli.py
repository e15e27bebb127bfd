"""The `wetclutch` CLI end to end against the real ECU on a real vcan0."""
from __future__ import annotations

import csv
import math
import time

import can
import e2e.p01

from conftest import CHANNEL, DB, DEFAULT_INI, IN_VM, WETCLUTCH_CLI, data_id, ini, run

CLI_TIMEOUT_S = 240.0 if IN_VM else 60.0   # the emulated guest imports matplotlib slowly


def _cli(command: str, *args: str, timeout_s: float = CLI_TIMEOUT_S):
    """``wetclutch COMMAND -i socketcan -c CHANNEL ARGS`` (bus options follow the subcommand)."""
    assert WETCLUTCH_CLI.is_file(), f"{WETCLUTCH_CLI} missing (host package not installed in .venv)"
    return run([str(WETCLUTCH_CLI), command, "-i", "socketcan", "-c", CHANNEL, *args],
               timeout_s=timeout_s)


def _frames(path) -> list[can.Message]:
    with can.LogReader(str(path)) as reader:
        return [m for m in reader if not m.is_error_frame]


def test_wetclutch_engage_end_to_end(ecu, monitor, tmp_path):
    cfg = ini()
    speed_rpm = cfg.getfloat("rig", "speed_in_rpm")
    j_kgm2 = cfg.getfloat("rig", "j_in_kgm2")
    p_kPa = min(800.0, 0.5 * cfg.getfloat("clutch", "max_pressure_kPa", fallback=1600.0))
    log, plot, results = tmp_path / "engage.log", tmp_path / "engage.png", tmp_path / "results.csv"
    t0 = time.time()
    r = _cli("engage", "--config", str(DEFAULT_INI), "--profile", f"step:{p_kPa:g}",
             "--speed-rpm", f"{speed_rpm:g}", "--timeout-s", "20", "--log", str(log), "--plot", str(plot),
             "--results", str(results))
    assert r.returncode == 0, f"wetclutch engage exited {r.returncode}: {r.stderr}\n{r.stdout}"
    assert "Traceback" not in r.stderr
    assert "engagement" in r.stdout and "lock" in r.stdout.lower(), r.stdout
    print(r.stdout)

    rows = list(csv.DictReader(results.open()))
    assert len(rows) == 1, rows
    row = rows[0]
    assert str(row.get("locked")).lower() in ("true", "1"), row
    e_ref_J = 0.5 * j_kgm2 * (speed_rpm * math.pi / 30.0) ** 2     # inertia stopped by the pack
    assert 0.0 < float(row["lockup_time_s"]) < 20.0, row

    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and plot.stat().st_size > 5000

    frames = _frames(log)
    by_id: dict[int, list[can.Message]] = {}
    for m in frames:
        by_id.setdefault(m.arbitration_id, []).append(m)
    pid, sid = DB.get_message_by_name("PressureCmd").frame_id, DB.get_message_by_name("Status").frame_id
    assert pid in by_id and sid in by_id, f"log lacks PressureCmd/Status: {sorted(by_id)}"
    # The CLI's commands carry valid E2E (checked with autosar-e2e) and an in-order counter.
    cmds = by_id[pid]
    assert all(e2e.p01.e2e_p01_check(bytearray(m.data), data_id("PressureCmd")) for m in cmds)
    steps = [((b.data[1] & 0xF) - (a.data[1] & 0xF)) % 15 for a, b in zip(cmds, cmds[1:])]
    assert steps.count(0) == 0, "the CLI repeated an alive counter"
    assert max(DB.decode_message(pid, m.data)["Pressure_kPa"] for m in cmds) == p_kPa
    status = [(m.timestamp, DB.decode_message(sid, m.data, decode_choices=False)) for m in by_id[sid]]
    t_lock = next((t for t, s in status if s["ClutchState"] == 2), None)
    assert t_lock is not None, "no LOCKED Status in the CLI's log"
    t_apply = next((m.timestamp for m in cmds if DB.decode_message(pid, m.data)["Pressure_kPa"] > 0), None)
    assert t_apply is not None and t_apply < t_lock, "no pressurised PressureCmd before the lock-up"
    # On socketcan the kernel's broadcast manager sends the CLI's cycle, not a Python thread.
    assert "PressureCmd every 10 ms by kernel BCM" in r.stdout, r.stdout
    during = [m.timestamp for m in cmds if t_apply - 0.1 <= m.timestamp <= t_lock]
    worst_gap_ms = max((b - a) * 1e3 for a, b in zip(during, during[1:]))
    # A safe state between the apply and the lock-up interrupts the engagement: the pack opens
    # and the ECU's next engagement starts its energy from 0. Natively that must not happen;
    # in the emulated guest a stall of the whole guest can still cause it (reported).
    interrupted = [round(t - t_apply, 3) for t, s in status if t_apply <= t <= t_lock and s["SafeState"] == 1]
    if interrupted:
        assert IN_VM, f"the ECU went to its safe state at t = {interrupted} s during `wetclutch engage` " \
                      f"natively (worst PressureCmd gap {worst_gap_ms:.1f} ms)"
        print(f"NOTE: the emulated guest stalled: safe state at t = {interrupted} s during the engagement "
              f"(worst PressureCmd gap {worst_gap_ms:.1f} ms); energies of the interrupted engagement not checked")
    else:
        assert IN_VM or worst_gap_ms < 25.0, f"PressureCmd gap {worst_gap_ms:.1f} ms natively"
        # The CLI integrates torque x slip over the frames' timestamps. That is faithful unless
        # the ECU stepped late (FaultOverrun: it then catches up in a burst and the timestamps
        # bunch up), which happens in the emulated guest: there the check needs an on-time run.
        rig = DB.get_message_by_name("RigCmd").frame_id
        t_coast = next((m.timestamp for m in by_id.get(rig, []) if DB.decode_message(rig, m.data,
                        decode_choices=False)["RigMode"] == 2), None)
        assert t_coast is not None, "no RigCmd COAST in the CLI's log"
        overrun = any(s["FaultOverrun"] == 1 for t, s in status if t_coast <= t <= t_lock + 0.3)
        if not overrun:
            assert abs(float(row["energy_J"]) - e_ref_J) <= 0.10 * e_ref_J, \
                f"CLI energy {row['energy_J']} J vs 1/2 J w0^2 = {e_ref_J:.1f} J"
        else:
            assert IN_VM, "the ECU overran during `wetclutch engage` natively"
            # bunched timestamps blur the integral, not its size (10 guest runs: within 3.6 %)
            assert abs(float(row["energy_J"]) - e_ref_J) <= 0.25 * e_ref_J, \
                f"CLI energy {row['energy_J']} J vs 1/2 J w0^2 = {e_ref_J:.1f} J (25 % after an overrun)"
            print(f"NOTE: the ECU overran during the engagement (emulated guest); CLI energy {row['energy_J']} J "
                  f"checked to 25 % only")
        # The ECU's engagement energy as the CLI logged it, an EnergyWear after lock-up: 5 %
        # (the CLI waits for one; a receiver that falls behind may have lost the first).
        ew = DB.get_message_by_name("EnergyWear").frame_id
        after = [DB.decode_message(ew, m.data)["EnergyEngage_kJ"] * 1e3 for m in by_id.get(ew, [])
                 if m.timestamp > t_lock]
        assert after, "no EnergyWear frame after lock-up in the CLI's log"
        assert abs(after[0] - e_ref_J) <= 0.05 * e_ref_J, f"ECU energy at lock-up {after[0]} J vs {e_ref_J:.1f} J"
        # ... and as the CLI reports it ("energy (ECU)", the engagement's EnergyEngage).
        assert abs(float(row["ecu_energy_J"]) - e_ref_J) <= 0.05 * e_ref_J, \
            f"CLI reports ECU energy {row['ecu_energy_J']} J vs 1/2 J w0^2 = {e_ref_J:.1f} J"
    print(f"worst PressureCmd gap during the engagement {worst_gap_ms:.1f} ms")
    # The ECU saw no bad frame from the CLI during the whole run.
    d = monitor.diag(time.time())
    assert d["CrcErrors"] == 0 and d["SeqErrors"] == 0 and d["Malformed"] == 0, d
    assert monitor.since(t0, "Status")


def _counter_gaps(frames) -> list[tuple[float, float]]:
    """(t_before, t_after) of each place where a receiver's Status stream skips alive counters."""
    return [(a.timestamp, b.timestamp) for a, b in zip(frames, frames[1:])
            if ((b.data[1] & 0x0F) - (a.data[1] & 0x0F)) % 15 != 1]


def test_wetclutch_log_records_the_bus(ecu, monitor, tmp_path):
    # candump -L text (python-can's .log): absolute timestamps to the microsecond, so each logged
    # frame is found among the monitor's by its kernel receive time (the same for every socket
    # on vcan0) and its bytes; a Status frame repeats its bytes every 15 frames in steady state
    out = tmp_path / "bus.log"
    duration_s = 3.0
    t0 = time.time()
    r = _cli("log", "-o", str(out), "--duration-s", f"{duration_s:g}")
    t1 = time.time()
    assert r.returncode == 0, f"wetclutch log exited {r.returncode}: {r.stderr}"
    assert "Traceback" not in r.stderr
    logged = _frames(out)
    names = {}
    for m in logged:
        msg = DB.get_message_by_frame_id(m.arbitration_id)
        DB.decode_message(m.arbitration_id, m.data)            # every frame decodes with the DBC
        names[msg.name] = names.get(msg.name, 0) + 1
    assert names.get("Status", 0) >= (0.5 if IN_VM else 0.9) * duration_s / 0.010, names
    assert names.get("Thermal", 0) >= 1 and names.get("Speeds", 0) >= 1, names
    # The log holds exactly the bus: nothing altered, invented or reordered, and nothing missing
    # that the monitor received. A receiver whose socket overflows loses frames (the emulated
    # guest can stall a process for a second); such a loss shows in that receiver's own stream as
    # a skip of the E2E alive counter, and it is allowed only there, and only in the guest.
    sid = DB.get_message_by_name("Status").frame_id
    theirs = [m for m in logged if m.arbitration_id == sid]
    assert theirs, "no Status frame logged"
    assert all(b.timestamp > a.timestamp for a, b in zip(theirs, theirs[1:])), "logged frames out of order"
    ours = [can.Message(timestamp=f.t, arbitration_id=f.frame_id, data=f.data)
            for f in monitor.since(t0 - 1.0, "Status") if f.t <= t1 + 0.5]

    def key(m):
        return f"{m.timestamp:.6f}", bytes(m.data)

    ours_keys, their_keys = {key(m) for m in ours}, {key(m) for m in theirs}
    span = (theirs[0].timestamp, theirs[-1].timestamp)
    not_seen = [m for m in theirs if key(m) not in ours_keys]          # the monitor lacks them
    not_logged = [m for m in ours if span[0] <= m.timestamp <= span[1] and key(m) not in their_keys]

    def in_gap(m, gaps):
        return any(a < m.timestamp < b for a, b in gaps)

    our_gaps, their_gaps = _counter_gaps(ours), _counter_gaps(theirs)
    unexplained = [m for m in not_seen if not in_gap(m, our_gaps)] + \
                  [m for m in not_logged if not in_gap(m, their_gaps)]
    assert not unexplained, (f"{len(unexplained)} Status frames differ between the log and the bus without "
                             f"a loss to explain them, first at {unexplained[0].timestamp:.6f}")
    if not_seen or not_logged:
        assert IN_VM, f"natively a receiver lost frames: {len(not_logged)} not logged, {len(not_seen)} not seen"
        print(f"NOTE: the emulated guest's receivers lost frames: {len(not_logged)} not logged "
              f"({len(their_gaps)} counter skips in the log), {len(not_seen)} not seen by the monitor")
    assert len(theirs) - len(not_seen) >= 0.5 * len(theirs), "the log and the monitor share too few frames"

    dec = run([str(WETCLUTCH_CLI), "decode", str(out), "-o", str(tmp_path / "bus.csv")], timeout_s=CLI_TIMEOUT_S)
    assert dec.returncode == 0, dec.stderr
    header = (tmp_path / "bus.csv").read_text().splitlines()[0]
    assert "Torque_Nm" in header and "ClutchState" in header, header
