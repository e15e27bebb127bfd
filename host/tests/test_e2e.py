"""E2E Profile 1: our frames against autosar-e2e and an independent CRC-8 SAE J1850."""
import e2e.p01
import pytest

from wetclutch import dbc
from wetclutch.protection import E2EReceiver, E2ESender, E2EStatus, protect


def crc8_j1850(data: bytes, init: int = 0xFF, xorout: int = 0xFF) -> int:
    """Bitwise CRC-8, polynomial 0x1D, MSB first (written here from the definition)."""
    crc = init
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ xorout


def p01_crc(frame: bytes, data_id: int) -> int:
    # AUTOSAR chains Crc_CalculateCRC8 so that the net effect is start 0x00, no final XOR,
    # over the data ID low byte, high byte, then bytes 1..7.
    return crc8_j1850(bytes([data_id & 0xFF, data_id >> 8]) + frame[1:], init=0x00, xorout=0x00)


def test_crc8_j1850_check_value():
    assert crc8_j1850(b"123456789") == 0x4B
    from e2e import crc
    assert crc.calculate_crc8(b"123456789") == 0x4B


def test_data_ids_come_from_dbc():
    db = dbc.load()
    ids = {m.name: dbc.e2e_data_id(m) for m in db.messages if dbc.e2e_data_id(m)}
    assert ids == {"PressureCmd": 0x1100, "TorqueCmd": 0x1101, "RigCmd": 0x1110, "RigLoadCmd": 0x1111,
                   "Status": 0x1200}
    assert dbc.cycle_time_s(db.get_message_by_name("PressureCmd")) == pytest.approx(0.01)


@pytest.mark.parametrize("data_id", [0x1100, 0x1101, 0x1110, 0x1111, 0x1200])
def test_protect_matches_independent_crc_and_autosar_e2e(data_id):
    payload = bytes([0, 0x30, 0x12, 0x34, 0x56, 0x78, 0x9A, 0xBC])
    for counter in range(15):
        frame = protect(payload, data_id, counter)
        assert frame[1] & 0x0F == counter
        assert frame[1] & 0xF0 == 0x30          # the upper nibble is payload, kept
        assert frame[2:] == payload[2:]
        assert frame[0] == p01_crc(frame, data_id)
        ref = bytearray(frame)
        ref[0] = 0
        e2e.p01.e2e_p01_protect(ref, data_id, increment_counter=False)
        assert ref[0] == frame[0]
    with pytest.raises(ValueError):
        protect(payload, data_id, 15)


def test_sender_counts_0_to_14_and_wraps():
    s = E2ESender(0x1100)
    counters = [s.next(bytes(8))[1] & 0x0F for _ in range(32)]
    assert counters == [i % 15 for i in range(32)]


def test_receiver_states_and_counts():
    did = 0x1200
    r = E2EReceiver(did)
    f = lambda c: protect(bytes([0, 0, 1, 2, 3, 4, 5, 6]), did, c)  # noqa: E731
    assert r.check(f(3)) is E2EStatus.INITIAL
    assert r.check(f(4)) is E2EStatus.OK
    assert r.check(f(4)) is E2EStatus.REPEATED
    bad = bytearray(f(5))
    bad[0] ^= 0x01
    assert r.check(bytes(bad)) is E2EStatus.WRONG_CRC
    assert r.check(f(7)) is E2EStatus.OK_SOME_LOST      # 5 and 6 lost
    assert r.check(f(14)) is E2EStatus.OK_SOME_LOST     # 8..13 lost
    assert r.check(f(0)) is E2EStatus.OK                # wrap 14 -> 0
    assert r.check(f(0)[:7]) is E2EStatus.MALFORMED
    c15 = bytearray(bytes([0, 0x0F, 1, 2, 3, 4, 5, 6]))
    c15[0] = p01_crc(bytes(c15), did)
    assert r.check(bytes(c15)) is E2EStatus.BAD_COUNTER
    st = r.snapshot()
    # named and classified as wetclutch-ecu does: counter 15 is Malformed, a repeat a SeqError
    assert (st.ok, st.seq_errors, st.crc_errors, st.lost_frames, st.malformed) == \
        (5, 1, 1, 2 + 6, 2)
    assert st.text() == "CrcErrors 1, SeqErrors 1, Malformed 2, LostFrames 8"


def test_a_wrong_crc_counts_as_a_crc_error_whatever_the_counter():
    """The ECU checks the CRC before the counter (firmware_sim/e2e_p01.c): a frame with a bad
    CRC and the invalid counter 15 is a CrcError there, so it is one here too."""
    did = 0x1200
    r = E2EReceiver(did)
    c15 = bytearray(bytes([0, 0x0F, 1, 2, 3, 4, 5, 6]))
    c15[0] = p01_crc(bytes(c15), did) ^ 0x01
    assert r.check(bytes(c15)) is E2EStatus.WRONG_CRC
    assert r.snapshot().crc_errors == 1 and r.snapshot().malformed == 0


def test_host_counter_names_are_the_ecus_diagnostic_signals():
    """The names the host prints are signals of the ECU's diagnostic frames in the DBC."""
    from wetclutch.protection import ECU_COUNTER_NAMES, E2EStats

    db = dbc.load()
    fields = {f.name for f in __import__("dataclasses").fields(E2EStats)} - {"ok"}
    assert set(ECU_COUNTER_NAMES) == fields
    for message, signal in ECU_COUNTER_NAMES.values():
        assert signal in [s.name for s in db.get_message_by_name(message).signals]


def test_wrong_data_id_is_a_crc_error():
    r = E2EReceiver(0x1200)
    assert r.check(protect(bytes(8), 0x1100, 1)) is E2EStatus.WRONG_CRC


def test_cyclic_pressure_frames_on_the_bus(channel, bench):
    """Frames as another node sees them: consecutive counters, valid CRCs, 10 ms period."""
    import time

    import can

    with can.Bus(interface="virtual", channel=channel) as spy:
        bench.set_pressure(123.4)
        frames = []
        end = time.monotonic() + 0.6
        while time.monotonic() < end:
            m = spy.recv(timeout=0.1)
            if m is not None and m.arbitration_id == 0x100:
                frames.append(m)
    bench.stop_pressure()
    assert len(frames) >= 30
    counters = [m.data[1] & 0x0F for m in frames]
    assert all((b - a) % 15 == 1 for a, b in zip(counters, counters[1:]))
    assert all(m.data[0] == p01_crc(bytes(m.data), 0x1100) for m in frames)
    raw = {int.from_bytes(m.data[2:4], "little") for m in frames}
    assert raw == {1234}                                   # 0.1 kPa per bit
    # the DBC period on absolute deadlines: the median interval (a loaded CPU delays some)
    intervals = sorted(b.timestamp - a.timestamp for a, b in zip(frames, frames[1:]))
    assert intervals[len(intervals) // 2] == pytest.approx(0.010, abs=0.0015)
