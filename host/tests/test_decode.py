"""Decoding against hand-packed bytes (the DBC's scaling applied by hand), E2E flags, unknown IDs."""
import struct

import can
import pytest

from wetclutch import decode
from wetclutch.protection import protect


def speeds_frame(t):
    # Speeds: SpeedIn int16 0.5 rpm, SpeedOut int16 0.5 rpm, PressureAct uint16 0.1 kPa, Force 1 N
    return can.Message(timestamp=t, arbitration_id=0x201, is_extended_id=False,
                       data=struct.pack("<hhHH", 2000, -10, 1234, 4000))


def status_frame(t, counter, crc_ok=True):
    # Status: state bits 12-13, torque int16 0.05 N m at byte 2, slip 14 bits signed 2 rpm from
    # bit 32, mu 10 bits 0.0005 from bit 46
    body = bytearray(8)
    body[1] = (1 << 4) | (0 << 6)                       # ClutchState SLIPPING
    body[2:4] = struct.pack("<h", 600)                  # 30.0 N m
    body[4:7] = (450 | 200 << 14).to_bytes(3, "little")  # 900 rpm, mu 0.1
    body[7] = 0x81                                      # FaultCmdTimeout + SafeState
    data = bytearray(protect(body, 0x1200, counter))
    if not crc_ok:
        data[0] ^= 0x10
    return can.Message(timestamp=t, arbitration_id=0x200, is_extended_id=False, data=bytes(data))


def test_decoded_values_follow_the_dbc_scaling():
    frames = [speeds_frame(1.0), status_frame(1.01, 0), status_frame(1.02, 0),
              status_frame(1.03, 1, crc_ok=False),
              can.Message(timestamp=1.04, arbitration_id=0x333, data=b"\x00", is_extended_id=False),
              can.Message(timestamp=1.05, arbitration_id=0x333, data=b"\x00", is_extended_id=False),
              can.Message(timestamp=1.06, arbitration_id=0x200, data=b"\x00", is_extended_id=True),
              can.Message(timestamp=1.07, arbitration_id=0x201, data=b"\x01\x02",
                          is_extended_id=False)]  # too short for Speeds
    out = decode.decode_frames(frames)
    sp = out.rows[0]
    assert (sp["SpeedIn_rpm"], sp["SpeedOut_rpm"], sp["Force_N"]) == (1000.0, -5.0, 4000)
    assert sp["PressureAct_kPa"] == pytest.approx(123.4)
    st = out.rows[1]
    assert st["e2e"] == "INITIAL"
    assert (st["ClutchState"], st["Torque_Nm"], st["Slip_rpm"]) == (1, 30.0, 900.0)
    assert st["Mu"] == pytest.approx(0.1)
    assert (st["FaultCmdTimeout"], st["SafeState"], st["FaultE2E"]) == (1, 1, 0)
    assert [r["e2e"] for r in out.rows[1:]] == ["INITIAL", "REPEATED", "WRONGCRC"]
    assert out.rejected == {("Status", "REPEATED"): 1, ("Status", "WRONGCRC"): 1}
    assert out.unknown == {0x333: 2, 0x200: 1}          # 0x200 extended is not Status
    assert out.unknown_text() == "0x200 x1, 0x333 x2"
    assert out.malformed == {"Speeds": 1}
    # rejected frames are shown but never trusted in series
    series = decode.series(out.rows)
    assert len(series["Torque_Nm"][0]) == 1
    assert series["SpeedIn_rpm"][0] == [0.0]


def test_csv_round_trip(tmp_path):
    out = decode.decode_frames([speeds_frame(5.0), status_frame(5.01, 3)])
    path = tmp_path / "dec.csv"
    decode.write_csv(out, path)
    assert decode.is_decoded_csv(path)
    rows = decode.read_decoded_csv(path)
    assert rows[0]["message"] == "Speeds" and rows[0]["SpeedIn_rpm"] == 1000.0
    assert rows[1]["Torque_Nm"] == 30.0 and rows[1]["e2e"] == "INITIAL"
    assert rows[1]["timestamp"] == pytest.approx(5.01)


def test_table_spells_out_choices():
    text = decode.format_table(decode.decode_frames([status_frame(0.0, 0)]))
    assert "ClutchState=SLIPPING" in text and "SafeState=SAFE" in text
    assert "Torque_Nm=30 Nm" in text
