"""Value ranges, profiles and config keys: pure Python, no ECU needed."""
from __future__ import annotations

import math

import numpy as np
import pytest

from wetclutch.studies.common import (StudyError, check_key, load_config, parse_profile,
                                      parse_values)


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
