import pytest

from wetclutch import profile
from wetclutch.errors import UsageError


def test_step_and_ramp():
    s = profile.parse("step:800")
    assert [s(t) for t in (0.0, 0.5, 100.0)] == [800.0, 800.0, 800.0]
    r = profile.parse("ramp:1000:0.5")
    assert r(0.0) == 0.0
    assert r(0.25) == pytest.approx(500.0)
    assert r(0.5) == pytest.approx(1000.0)
    assert r(3.0) == pytest.approx(1000.0)


def test_csv_profile_holds_each_row(tmp_path):
    f = tmp_path / "p.csv"
    f.write_text("t_s,pressure_kPa\n# comment\n0.1,200\n0.3,600\n\n0.5,100\n")
    p = profile.parse(str(f))
    assert p(0.05) == 0.0          # nothing commanded before the first point
    assert p(0.1) == 200.0 and p(0.2) == 200.0 and p(0.2999) == 200.0
    assert p(0.3) == 600.0 and p(0.4) == 600.0
    assert p(0.5) == 100.0 and p(9.0) == 100.0
    assert p.peak_kPa == 600.0


@pytest.mark.parametrize("text, fragment", [
    ("t_s,pressure_kPa\n0,100\n0.1,abc\n", "line 3: 'abc' is not a number"),
    ("t_s,pressure_kPa\n0,100\n0.2,100\n0.1,100\n", "line 4: time 0.1 s does not increase"),
    ("t_s,pressure_kPa\n0,3500\n", "line 2: pressure 3500 kPa out of range [0, 3000] kPa"),
    ("t_s,pressure_kPa\n0,-1\n", "out of range"),
    ("t_s,pressure_kPa\n", "no data rows"),
    ("time,p\n0,1\n", "header must be 't_s,pressure_kPa'"),
    ("0,100,7\n", "line 1: expected 2 columns"),
    ("-0.1,100\n", "time -0.1 s is negative"),
    ("0,nan\n", "not a finite number"),
])
def test_bad_csv_profiles(tmp_path, text, fragment):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(UsageError) as err:
        profile.parse(str(f))
    assert fragment in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("spec, fragment", [
    ("step:3001", "out of range [0, 3000]"), ("step:x", "'x' is not a number"),
    ("ramp:100", "expected ramp:KPA:SECONDS"), ("ramp:100:0", "must be positive"),
    ("nonsense", "expected step:KPA"), ("missing.csv", "cannot read profile missing.csv"),
])
def test_bad_specs(spec, fragment):
    with pytest.raises(UsageError) as err:
        profile.parse(spec)
    assert fragment in str(err.value)


def test_a_utf8_byte_order_mark_is_not_part_of_the_header(tmp_path):
    """Spreadsheets export CSV with a BOM; the header is still t_s,pressure_kPa."""
    f = tmp_path / "bom.csv"
    f.write_bytes(b"\xef\xbb\xbft_s,pressure_kPa\n0,100\n0.2,300\n")
    p = profile.parse(str(f))
    assert p.times_s == (0.0, 0.2) and p.pressures_kPa == (100.0, 300.0)


@pytest.mark.parametrize("data, fragment", [
    (b"t_s,pressure_kPa\n0,100\x00\n", "line 2: a NUL byte (binary data, not CSV text)"),
    (b"t_s,pressure_kPa\n0,100\n\xff\xfe,1\n", "line 3: not UTF-8 text (byte 0xFF)"),
    (b"t_s,pressure_kPa\n0,\x1b[2J\x07\n", "line 2: '\\x1b[2J\\x07' is not a number"),
])
def test_binary_profiles_are_named_not_echoed(tmp_path, data, fragment):
    f = tmp_path / "bin.csv"
    f.write_bytes(data)
    with pytest.raises(UsageError) as err:
        profile.parse(str(f))
    text = str(err.value)
    assert fragment in text
    assert all(ch.isprintable() for ch in text), text


def test_a_directory_is_not_a_profile(tmp_path):
    d = tmp_path / "dir.csv"
    d.mkdir()
    with pytest.raises(UsageError, match="is a directory"):
        profile.parse(str(d))
