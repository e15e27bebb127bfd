"""Torque mode on a real vcan0: a TorqueCmd (built with cantools and autosar-e2e, sent by the
kernel's broadcast manager) yields the target in the ECU's Status frame within 5 % once slipping.

The rig is speed-controlled (default.ini with both speeds imposed, 1200/1000 rpm), so the clutch
keeps slipping at every target."""
from __future__ import annotations

import re
import time

import can
from conftest import CMD_PERIOD_S, DB, DEFAULT_INI, SLACK_S, WAIT_S, cmd_frame

TORQUE_TOL = 0.05          # the requirement: within 5 % once slipping
SETTLE_S = 0.4 + SLACK_S   # after a change of the target: fill, actuator lag (and the guest's noise)
ADAPT_LEARN = next(int(v) for v, n in DB.get_message_by_name("TorqueCmd")
                   .get_signal_by_name("AdaptMode").choices.items() if str(n) == "LEARN")


def speed_controlled_ini(path):
    text = DEFAULT_INI.read_text()
    for key, value in (("type", "speed_controlled"), ("speed_in_rpm", "1200"), ("speed_out_rpm", "1000")):
        text, n = re.subn(rf"^{key} = .*$", f"{key} = {value}", text, count=1, flags=re.M)
        assert n == 1, key
    path.write_text(text)
    return path


def torque_frames(target_Nm: float, first_counter: int) -> list[can.Message]:
    return [cmd_frame("TorqueCmd", first_counter + i, TorqueTarget_Nm=target_Nm, AdaptMode=ADAPT_LEARN)
            for i in range(15)]


def test_torque_command_gives_the_target_in_status(ecu_factory, monitor, bus, tmp_path):
    ecu = ecu_factory(speed_controlled_ini(tmp_path / "torque.ini"))
    monitor.wait_for("Status", lambda _d: True, WAIT_S, after=ecu.t_started - 1.0, what="any Status")
    task = bus.send_periodic(torque_frames(0.0, 0), CMD_PERIOD_S)
    try:
        monitor.wait_for("Status", lambda d: d["SafeState"] == 0, WAIT_S, after=ecu.t_started,
                         what="SafeState=0 under valid TorqueCmd")
        for target in (40.0, 120.0, 220.0):
            # the BCM keeps its frame index across modify_data, so the counter runs on
            task.modify_data(torque_frames(target, 0))
            t_set = time.time()
            time.sleep(SETTLE_S)
            t_from = time.time()
            time.sleep(0.5)
            sts = [r.decode() for r in monitor.since(t_from, "Status")]
            assert len(sts) >= 10, (target, len(sts))
            for s in sts:
                assert s["ClutchState"] == 1 and s["SafeState"] == 0, (target, s)
                assert abs(abs(s["Torque_Nm"]) - target) <= TORQUE_TOL * target, (target, s, time.time() - t_set)
            ad = monitor.wait_for("AdaptStatus", lambda d: d["CmdMode"] == 1, WAIT_S, after=t_from,
                                  what="AdaptStatus in torque mode").decode()
            assert ad["TorqueLimited"] == 0, ad
    finally:
        task.stop()
    diag = monitor.diag(after=time.time())
    assert diag["CrcErrors"] == 0 and diag["SeqErrors"] == 0, diag
