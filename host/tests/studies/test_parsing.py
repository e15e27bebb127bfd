"""Value ranges, profiles and config keys: pure Python, no ECU needed."""
from __future__ import annotations

import math

import numpy as np
import pytest

from wetclutch.studies.common import StudyError, check_key, load_config, parse_profile, parse_values


def test_linear_range_is_linspace():
    vs = parse_values("0.5:2.5:5")
    assert vs.values == pytest.approx([0.5, 1.0, 1.5, 2.0, 2.5])
    assert not vs.log
    assert parse_values("lin:0:1:3").values == pytest.approx([0.0, 0.5, 1.0])


def test_log_range_is_geometric():
    vs = parse_values("log:10:1000:3")
    assert vs.log
    assert vs.values == pytest.approx([10.0, 100.0, 1000.0])
    ratios = np.diff(np.log(np.array(parse_values("log:1:7:9").values, dtype=float)))
    assert np.allclose(ratios, ratios[0])


def test_list_keeps_numbers_and_words():
    assert parse_values("1, 2.5,4").values == (1.0, 2.5, 4.0)
    assert parse_values("uniform_wear,uniform_pressure").values == ("uniform_wear",
                                                                    "uniform_pressure")


def test_integer_key_range_must_be_whole():
    assert parse_values("2:12:6", integer=True).values == (2, 4, 6, 8, 10, 12)
    assert all(isinstance(v, int) for v in parse_values("2,4", integer=True).values)
    with pytest.raises(StudyError, match="integers"):
        parse_values("2:5:3", integer=True)
    with pytest.raises(StudyError, match="integer"):
        parse_values("2,2.5", integer=True)


@pytest.mark.parametrize("spec, msg", [
    ("", "empty"),
    ("1:2", "start:stop:count"),
    ("1:2:3:4", "start:stop:count"),
    ("a:2:3", "not a number"),
    ("1:2:0", "count"),
    ("1:2:x", "count"),
    ("log:0:10:3", "positive"),
    ("log:-1:10:3", "positive"),
    ("1,,2", "empty element"),
    ("nan:1:3", "not finite"),
    ("1,inf", "not finite"),
])
def test_bad_ranges(spec, msg):
    with pytest.raises(StudyError, match=msg):
        parse_values(spec)


def test_profiles():
    p = parse_profile("step:800")
    assert p.t_s == (0.0,) and p.pressure_kPa == (800.0,)
    r = parse_profile("ramp:500:0.2")
    assert r.t_s[0] == 0.0 and r.t_s[-1] == pytest.approx(0.2)
    assert r.pressure_kPa[0] == 0.0 and r.pressure_kPa[-1] == pytest.approx(500.0)
    assert all(b > a for a, b in zip(r.pressure_kPa, r.pressure_kPa[1:]))
    assert r.scaled_to(1000.0).pressure_kPa[-1] == pytest.approx(1000.0)
    for bad in ("step:x", "step:-1", "ramp:5", "ramp:5:0", "nosuchfile.csv"):
        with pytest.raises(StudyError):
            parse_profile(bad)


def test_profile_csv(tmp_path):
    f = tmp_path / "p.csv"
    f.write_text("t_s,pressure_kPa\n0,0\n0.1,300\n0.5,600\n")
    p = parse_profile(str(f))
    assert p.t_s == (0.0, 0.1, 0.5) and p.pressure_kPa == (0.0, 300.0, 600.0)
    out = tmp_path / "o.csv"
    p.with_constant(speed_in_rpm=300.0).write_csv(out, 2.0)
    lines = out.read_text().splitlines()
    assert lines[0] == "t_s,pressure_kPa,speed_in_rpm"
    assert lines[-1].split(",")[0] == "2.0" and float(lines[-1].split(",")[2]) == 300.0
    f.write_text("t_s,pressure_kPa\n0,0\n0,300\n")
    with pytest.raises(StudyError, match="increase"):
        parse_profile(str(f))
    f.write_text("time,p\n0,0\n")
    with pytest.raises(StudyError, match="header"):
        parse_profile(str(f))


def test_config_keys_checked(default_ini):
    cfg = load_config(default_ini)
    check_key(cfg, "clutch.faces")
    assert cfg.get("clutch", "spring_force_N")  # key case kept, as inih does
    with pytest.raises(StudyError, match="unknown config key 'clutch.facez'"):
        check_key(cfg, "clutch.facez")
    with pytest.raises(StudyError, match=r"no section \[clutchh\]"):
        check_key(cfg, "clutchh.faces")
    with pytest.raises(StudyError, match="SECTION.KEY"):
        check_key(cfg, "faces")
    with pytest.raises(StudyError, match="not found"):
        load_config("/nonexistent/x.ini")
    assert math.isfinite(float(cfg.get("clutch", "r_inner_m")))


def test_one_csv_means_one_pressure_history_for_engage_sweep_and_the_offline_ecu(tmp_path, ecu, default_ini):
    """`wetclutch engage --profile F.csv` (wetclutch.profile), `wetclutch sweep --profile F.csv`
    (parse_profile) and `wetclutch-ecu --offline F.csv` all hold each row until the next one."""
    import csv
    import subprocess

    from wetclutch import profile as host_profile

    f = tmp_path / "p.csv"
    f.write_text("t_s,pressure_kPa\n0,0\n0.0105,200\n0.0307,600\n0.0505,100\n")
    engage = host_profile.parse(str(f))
    sweep = parse_profile(str(f))
    out = tmp_path / "trace.csv"
    r = subprocess.run([str(ecu), "--offline", str(f), "--out", str(out), "--config", str(default_ini),
                        "--duration", "0.08"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader(out.open()))
    dt = float(rows[1]["t_s"]) - float(rows[0]["t_s"])
    assert len(rows) == 81 and dt == pytest.approx(0.001)
    checked = 0
    for row in rows[1:]:
        t_start = float(row["t_s"]) - dt          # a row shows the step that ends at its t_s
        held = next(p for t, p in zip(reversed(sweep.t_s), reversed(sweep.pressure_kPa)) if t <= t_start + 1e-12)
        assert float(row["pressure_cmd_kPa"]) == pytest.approx(engage(t_start), abs=1e-3), row
        assert held == engage(t_start)
        checked += 1
    assert checked == 80
    assert {engage(t) for t in (0.02, 0.03)} == {200.0} and engage(0.0306) == 200.0 and engage(0.031) == 600.0


def test_configs_are_read_as_the_ecu_reads_them(tmp_path, ecu, default_ini):
    """Full-line comments only: a config wetclutch-ecu refuses for an inline comment is refused
    by the studies too (naming the key), and one it takes is taken."""
    import subprocess

    text = default_ini.read_text()
    assert "\nfaces = " in text
    bad = tmp_path / "inline.ini"
    import re
    bad.write_text(re.sub(r"\nr_outer_m = ([^\n]*)", r"\nr_outer_m = \1 ; note",
                          text.replace("\nfaces = ", "\n; a full-line comment\nfaces = ", 1), count=1))
    prof = tmp_path / "p.csv"
    prof.write_text("t_s,pressure_kPa\n0,100\n")
    r = subprocess.run([str(ecu), "--offline", str(prof), "--out", str(tmp_path / "t.csv"), "--config", str(bad),
                        "--duration", "0.01"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 3 and "r_outer_m" in r.stderr, r.stderr
    cfg = load_config(bad)
    assert cfg.get("clutch", "r_outer_m").endswith(" ; note")
    with pytest.raises(StudyError, match="r_outer_m"):
        from wetclutch.studies.common import get_float
        get_float(cfg, "clutch.r_outer_m")
    ok = load_config(default_ini)
    assert get_float(ok, "clutch.r_outer_m") == float(re.search(r"\nr_outer_m = ([^\n]*)", text).group(1))
