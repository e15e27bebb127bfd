"""The DBC loads in cantools, and the cantools-generated C code (pack_stdin, built from the
generated wcf.c) packs the same physical values to the same bytes as cantools' Python encoder,
for every message and signal."""
import random
import subprocess

import cantools
import pytest

from conftest import DBC

CONTRACT_E2E = {"PressureCmd": 0x1100, "RigCmd": 0x1110, "RigLoadCmd": 0x1111, "Status": 0x1200}
CONTRACT_CYCLE_MS = {"PressureCmd": 10, "Status": 10, "Speeds": 10, "Thermal": 100, "EnergyWear": 100,
                     "DiagRx": 1000, "DiagRt": 1000, "DiagBus": 1000}
# float32 arithmetic in the generated C (--use-float) resolves raw values exactly only below
# ~2^20 with a 0.2 LSB margin: the 24-bit EnergyTotal_kJ is tested up to raw 1e6 (100000 kJ).
FLOAT_EXACT_RAW = 1_000_000


def test_dbc_loads_and_matches_the_contract():
    db = cantools.database.load_file(DBC, strict=True)
    names = {m.name for m in db.messages}
    assert set(CONTRACT_E2E) | set(CONTRACT_CYCLE_MS) <= names
    for m in db.messages:
        assert m.length == 8 and not m.is_extended_frame, m.name
        attrs = m.dbc.attributes
        if m.name in CONTRACT_E2E:
            assert attrs["E2E_DataID"].value == CONTRACT_E2E[m.name]
            crc, ctr = m.get_signal_by_name(f"{m.name}_CRC"), m.get_signal_by_name(f"{m.name}_Counter")
            assert (crc.start, crc.length, ctr.start, ctr.length) == (0, 8, 8, 4)
        if m.name in CONTRACT_CYCLE_MS:
            assert m.cycle_time == CONTRACT_CYCLE_MS[m.name]
        for s in m.signals:
            assert s.minimum is not None and s.maximum is not None, (m.name, s.name)


def signal_values(sig, rng, n):
    """Physical values on the raw grid, nudged by up to 0.3 LSB (clear of rounding ties),
    including both range ends."""
    lo_raw = round((sig.minimum - sig.offset) / sig.scale)
    hi_raw = round((sig.maximum - sig.offset) / sig.scale)
    hi_raw = min(hi_raw, FLOAT_EXACT_RAW)
    raws = [lo_raw, hi_raw] + [rng.randint(lo_raw, hi_raw) for _ in range(n - 2)]
    out = []
    for i, r in enumerate(raws):
        nudge = 0.0 if i < 2 else rng.uniform(-0.3, 0.3)
        if (r == lo_raw and nudge < 0) or (r == hi_raw and nudge > 0):
            nudge = -nudge
        out.append((r + nudge) * sig.scale + sig.offset)
    return out


def test_c_and_python_pack_the_same_bytes(pack_bin):
    db = cantools.database.load_file(DBC, strict=True)
    rng = random.Random(12122026)
    n_frames = 60
    lines, expected = [], []
    for m in db.messages:
        per_sig = [signal_values(s, rng, n_frames) for s in m.signals]
        for k in range(n_frames):
            values = {s.name: per_sig[i][k] for i, s in enumerate(m.signals)}
            expected.append((m.name, values, db.encode_message(m.name, values, strict=True).hex()))
            lines.append(m.name + " " + " ".join(repr(values[s.name]) for s in m.signals))
    p = subprocess.run([str(pack_bin)], input="\n".join(lines) + "\n", capture_output=True, text=True,
                       check=True, timeout=30)
    got = p.stdout.split()
    assert len(got) == len(expected)
    mismatches = [(name, vals, want, have) for (name, vals, want), have in zip(expected, got) if want != have]
    assert not mismatches, f"{len(mismatches)} of {len(got)} differ, first: {mismatches[0]}"


def test_pack_program_rejects_unknown_message(pack_bin):
    p = subprocess.run([str(pack_bin)], input="NoSuchFrame 1 2\nPressureCmd 1\n", capture_output=True,
                       text=True, check=True, timeout=10)
    assert p.stdout.split() == ["error", "error"]


@pytest.mark.parametrize("value,raw", [(0.57, 57), (0.29, 29), (655.35, 65535)])
def test_use_round_is_in_effect(pack_bin, value, raw):
    """Without --use-round the C encoder truncates (0.57 -> 56 at 0.01/bit)."""
    db = cantools.database.load_file(DBC, strict=True)
    m = db.get_message_by_name("EnergyWear")
    vals = {s.name: 0.0 for s in m.signals}
    vals["WearDepth_um"] = value
    line = "EnergyWear " + " ".join(repr(vals[s.name]) for s in m.signals)
    p = subprocess.run([str(pack_bin)], input=line + "\n", capture_output=True, text=True, check=True, timeout=10)
    data = bytes.fromhex(p.stdout.strip())
    assert db.decode_message("EnergyWear", data, scaling=False)["WearDepth_um"] == raw
