#!/usr/bin/env python3
"""Writes the A2L (ASAM MCD-2 MC) of wetclutch-ecu's XCP slave from the parameter and output tables.

    gen_a2l.py --json build/gen/wc_params.json --dbc dbc/wetclutch.dbc --out build/gen/wetclutch.a2l

Every address comes from the JSON (offsetof/sizeof of the ECU's own build, see tools/gen_params_json.c):
a CHARACTERISTIC per scalar parameter of the calibration segment (unit, table range, TAB_VERB for
enums), a MEASUREMENT per output (wc_out_t) and per ECU measurement (firmware_sim/ecu.h), the two
MEMORY_SEGMENTs and IF_DATA XCP (protocol layer, DAQ with its events, XCP on CAN with the default
[xcp] IDs). The verbal tables of the clutch state and the regime are the DBC's value tables.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from typing import Any

import cantools

# Outputs whose values are a DBC value table: output name -> (frame, signal).
ENUM_OUTPUTS = {"state": ("Status", "ClutchState"), "regime": ("Status", "Regime")}
DTYPE_LIMITS = {
    "UBYTE": (0, 255), "SLONG": (-2147483648, 2147483647), "ULONG": (0, 4294967295),
    "A_UINT64": (0, 18446744073709551615), "FLOAT32_IEEE": (-3.4e38, 3.4e38), "FLOAT64_IEEE": (-1.7e308, 1.7e308),
}


def q(text: str) -> str:
    """An A2L string literal."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def ident(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]", "_", text)


def real_type(size: int) -> str:
    return {4: "FLOAT32_IEEE", 8: "FLOAT64_IEEE"}[size]


def datatype(kind: str, size: int) -> str:
    kind = kind.upper()
    if kind == "REAL":
        return real_type(size)
    return {("INT", 4): "SLONG", ("ENUM", 4): "SLONG", ("U32", 4): "ULONG", ("U64", 8): "A_UINT64",
            ("BOOL", 1): "UBYTE"}[(kind, size)]


class A2L:
    def __init__(self) -> None:
        self.lines: list[str] = []
        self.compu: dict[str, str] = {}   # name -> block

    def unit_method(self, unit: str, fmt: str = "%12.6") -> str:
        name = "CM_" + (ident(unit) if unit not in ("-", "") else "none")
        if name not in self.compu:
            self.compu[name] = (f"    /begin COMPU_METHOD {name} {q('identical, unit ' + unit)} IDENTICAL "
                                f"{q(fmt)} {q('' if unit == '-' else unit)}\n    /end COMPU_METHOD")
        return name

    def enum_method(self, name: str, values: list[tuple[int, str]], doc: str) -> str:
        cm, vt = f"CM_{ident(name)}", f"VT_{ident(name)}"
        pairs = " ".join(f"{v} {q(n)}" for v, n in values)
        self.compu[cm] = (f"    /begin COMPU_METHOD {cm} {q(doc)} TAB_VERB {q('%.0')} {q('')}\n"
                          f"      COMPU_TAB_REF {vt}\n    /end COMPU_METHOD\n"
                          f"    /begin COMPU_VTAB {vt} {q(doc)} TAB_VERB {len(values)} {pairs}\n    /end COMPU_VTAB")
        return cm


def build(tables: dict[str, Any], db: cantools.database.Database) -> str:
    x = tables["xcp"]
    real_size, int_size = x["real_size"], x["int_size"]
    cal, meas = x["cal"], x["meas"]
    ecu = {p["key"]: p for p in tables["params"] if p["scope"] == "ecu" and p["section"] == "xcp"}
    sim_dt = next(p for p in tables["params"] if p["name"] == "sim.dt_s")["default"]
    a = A2L()
    chars: list[str] = []
    for p in tables["params"]:
        if p["scope"] != "library" or p["struct"] not in ("params", "rig") or p["type"] == "table":
            continue
        base = cal["params_offset"] if p["struct"] == "params" else cal["rig_offset"]
        addr = cal["base"] + base + p["offset"]
        if p["type"] == "enum":
            cm = a.enum_method(p["name"], [(e["value"], e["name"]) for e in p["enum"]], p["doc"])
            rl, lo, hi = "RL_SLONG", 0, len(p["enum"]) - 1
        elif p["type"] == "int":
            cm, rl, lo, hi = a.unit_method(p["unit"], "%8.0"), "RL_SLONG", p["min"], p["max"]
        else:
            cm, rl, lo, hi = a.unit_method(p["unit"]), "RL_REAL", p["min"], p["max"]
        assert p["size"] == (real_size if p["type"] == "real" else int_size), p
        chars.append(f"    /begin CHARACTERISTIC {p['name']} {q(p['doc'])} VALUE 0x{addr:X} {rl} 0 {cm} {lo!r} {hi!r}\n"
                     f"      PHYS_UNIT {q(p['unit'])}\n    /end CHARACTERISTIC")
    measurements: list[str] = []

    def measurement(name: str, doc: str, kind: str, size: int, unit: str, addr: int, count: int = 1) -> None:
        dt = datatype(kind, size)
        if name in ENUM_OUTPUTS:
            frame, signal = ENUM_OUTPUTS[name]
            sig = db.get_message_by_name(frame).get_signal_by_name(signal)
            values = sorted((int(v), str(n)) for v, n in sig.choices.items())
            cm, lo, hi = a.enum_method(f"out.{name}", values, doc), values[0][0], values[-1][0]
        elif kind.upper() in ("BOOL",):
            cm, lo, hi = a.unit_method("-", "%1.0"), 0, 1
        else:
            cm = a.unit_method(unit, "%12.6" if kind.upper() == "REAL" else "%10.0")
            lo, hi = DTYPE_LIMITS[dt]
        extra = f"\n      MATRIX_DIM {count}" if count > 1 else ""
        measurements.append(f"    /begin MEASUREMENT {name} {q(doc)} {dt} {cm} 0 0 {lo!r} {hi!r}\n"
                            f"      ECU_ADDRESS 0x{addr:X}\n      PHYS_UNIT {q(unit)}{extra}\n    /end MEASUREMENT")

    for o in tables["outputs"]:
        measurement(o["name"], o["doc"], o["type"], o["size"], o["unit"], meas["base"] + meas["out_offset"] + o["offset"])
    for m in x["measurements"]:
        measurement(m["name"], m["doc"], m["type"], m["size"], m["unit"], meas["base"] + m["offset"], m["count"])

    step_us = round(sim_dt * 1e6)
    events = []
    for ev in x["events"]:
        cycle, unit = (step_us // 1000, 6) if ev["name"] == "step" and step_us % 1000 == 0 else \
                      ((step_us, 3) if ev["name"] == "step" else (1, 7))
        events.append(f"        /begin EVENT {q(ev['name'])} {q(ev['name'][:8])} {ev['number']} DAQ 0xFF {cycle} {unit} "
                      f"{ev['number']}\n        /end EVENT")
    name = x["a2l_name"]
    out = [
        "ASAP2_VERSION 1 71",
        f"/begin PROJECT {name} {q('wetclutch virtual wet-clutch ECU (generated by tools/gen_a2l.py)')}",
        f"  /begin HEADER {q('generated from build/gen/wc_params.json and dbc/wetclutch.dbc')}",
        f"    VERSION {q(tables.get('generator', ''))}",
        "  /end HEADER",
        f"  /begin MODULE {name} {q(x['id_text'])}",
        f"    /begin MOD_PAR {q('wetclutch-ecu')}",
        f"      /begin MEMORY_SEGMENT Cal {q('calibration: wc_params_t + wc_rig_params_t')} DATA FLASH INTERN "
        f"0x{cal['base']:X} {cal['size']} -1 -1 -1 -1 -1",
        "        /begin IF_DATA XCP",
        "          /begin SEGMENT 0 2 0 0 0",
        "            /begin CHECKSUM XCP_CRC_32 MAX_BLOCK_SIZE 0x10000 /end CHECKSUM",
        "            /begin PAGE 0 ECU_ACCESS_WITH_XCP_ONLY XCP_READ_ACCESS_WITH_ECU_ONLY XCP_WRITE_ACCESS_WITH_ECU_ONLY"
        " /end PAGE",
        "            /begin PAGE 1 ECU_ACCESS_WITH_XCP_ONLY XCP_READ_ACCESS_WITH_ECU_ONLY XCP_WRITE_ACCESS_NOT_ALLOWED"
        " /end PAGE",
        "          /end SEGMENT",
        "        /end IF_DATA",
        "      /end MEMORY_SEGMENT",
        f"      /begin MEMORY_SEGMENT Meas {q('measurement: the ECU state (ecu_t)')} VARIABLES RAM INTERN "
        f"0x{meas['base']:X} {meas['size']} -1 -1 -1 -1 -1",
        "      /end MEMORY_SEGMENT",
        "    /end MOD_PAR",
        f"    /begin MOD_COMMON {q('Intel byte order, natural alignment')}",
        "      BYTE_ORDER MSB_LAST",
        "      ALIGNMENT_BYTE 1", "      ALIGNMENT_WORD 2", "      ALIGNMENT_LONG 4",
        "      ALIGNMENT_FLOAT32_IEEE 4", "      ALIGNMENT_FLOAT64_IEEE 8", "      ALIGNMENT_INT64 8",
        "    /end MOD_COMMON",
        "    /begin IF_DATA XCP",
        "      /begin PROTOCOL_LAYER 0x0100 2000 2000 2000 2000 2000 2000 2000 "
        f"{x['max_cto']} {x['max_dto']} BYTE_ORDER_MSB_LAST ADDRESS_GRANULARITY_BYTE",
        "        OPTIONAL_CMD GET_COMM_MODE_INFO OPTIONAL_CMD GET_ID OPTIONAL_CMD GET_SEED OPTIONAL_CMD UNLOCK",
        "        OPTIONAL_CMD SET_MTA OPTIONAL_CMD UPLOAD OPTIONAL_CMD SHORT_UPLOAD OPTIONAL_CMD BUILD_CHECKSUM",
        "        OPTIONAL_CMD DOWNLOAD OPTIONAL_CMD SHORT_DOWNLOAD OPTIONAL_CMD SET_CAL_PAGE OPTIONAL_CMD GET_CAL_PAGE",
        "        OPTIONAL_CMD COPY_CAL_PAGE OPTIONAL_CMD GET_DAQ_PROCESSOR_INFO OPTIONAL_CMD GET_DAQ_RESOLUTION_INFO",
        "        OPTIONAL_CMD GET_DAQ_EVENT_INFO OPTIONAL_CMD FREE_DAQ OPTIONAL_CMD ALLOC_DAQ OPTIONAL_CMD ALLOC_ODT",
        "        OPTIONAL_CMD ALLOC_ODT_ENTRY",
        "      /end PROTOCOL_LAYER",
        f"      /begin DAQ DYNAMIC {ecu['daq_lists']['default']} {len(x['events'])} 0 OPTIMISATION_TYPE_DEFAULT "
        "ADDRESS_EXTENSION_FREE IDENTIFICATION_FIELD_TYPE_ABSOLUTE GRANULARITY_ODT_ENTRY_SIZE_DAQ_BYTE "
        f"{x['max_dto'] - 1} NO_OVERLOAD_INDICATION",
        "        /begin TIMESTAMP_SUPPORTED 1 SIZE_DWORD UNIT_1US TIMESTAMP_FIXED /end TIMESTAMP_SUPPORTED",
        *events,
        "      /end DAQ",
        f"      /begin XCP_ON_CAN 0x0100 CAN_ID_MASTER 0x{ecu['cmd_id']['default']:X} "
        f"CAN_ID_SLAVE 0x{ecu['res_id']['default']:X} BAUDRATE 500000",
        "      /end XCP_ON_CAN",
        "    /end IF_DATA",
        f"    /begin RECORD_LAYOUT RL_REAL FNC_VALUES 1 {real_type(real_size)} COLUMN_DIR DIRECT /end RECORD_LAYOUT",
        "    /begin RECORD_LAYOUT RL_SLONG FNC_VALUES 1 SLONG COLUMN_DIR DIRECT /end RECORD_LAYOUT",
        *chars,
        *measurements,
        *a.compu.values(),
        "  /end MODULE",
        "/end PROJECT",
        "",
    ]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", required=True, type=Path)
    ap.add_argument("--dbc", required=True, type=Path)
    ap.add_argument("--out", required=True, type=Path)
    args = ap.parse_args(argv)
    text = build(json.loads(args.json.read_text()), cantools.database.load_file(str(args.dbc)))
    tmp = args.out.with_suffix(".tmp")
    tmp.write_text(text, encoding="latin-1")
    tmp.replace(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
