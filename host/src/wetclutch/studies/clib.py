"""ctypes binding to the real C model library (lib/*.c built as build/lib/libwetclutch_py.so).

Only what the studies need: the parameter structs (mirrored field by field from
include/wc_params.h and checked against the compiler's layout through the probe functions of
validation/clib_shim.c), the friction/torque/heat helpers of include/wc_formulas.h and the
steady-state solver. The real type (float or double) is read from the library itself.

Parameters are filled the way the ECU fills them: wc_params_default() first, then every key of the
INI file whose name matches a field (the C struct fields are named exactly like the INI keys).
"""
from __future__ import annotations

import configparser
import ctypes as C
import os
from functools import lru_cache
from pathlib import Path

from .common import StudyError, find_pylib, load_config

PRESSURE_LAWS = {"uniform_wear": 0, "uniform_pressure": 1}
FRICTION_MODELS = {"constant": 0, "linear_temp": 1, "stribeck": 2, "table": 3}
REGIMES = {0: "boundary", 1: "mixed", 2: "hydrodynamic"}


class Lib:
    """The loaded library and its ctypes struct types."""

    def __init__(self, path: Path):
        try:
            self.dll = C.CDLL(str(path))
        except OSError as exc:
            raise StudyError(f"cannot load {path}: {exc}") from None
        self.path = path
        for probe in ("wc_py_sizeof_real", "wc_py_sizeof", "wc_py_offsetof"):
            if not hasattr(self.dll, probe):
                raise StudyError(f"{path} lacks {probe}: rebuild it with `make pylib`")
        self.dll.wc_py_sizeof_real.restype = C.c_size_t
        self.dll.wc_py_sizeof.restype = C.c_size_t
        self.dll.wc_py_sizeof.argtypes = [C.c_int]
        self.dll.wc_py_offsetof.restype = C.c_size_t
        self.dll.wc_py_offsetof.argtypes = [C.c_int]
        size = self.dll.wc_py_sizeof_real()
        if size == 4:
            self.real = C.c_float
        elif size == 8:
            self.real = C.c_double
        else:
            raise StudyError(f"{path}: unexpected wc_real_t size {size}")
        self.is_double = size == 8
        R = self.real

        class MuTable(C.Structure):
            _fields_ = [("v_m_s", C.POINTER(R)), ("temp_C", C.POINTER(R)), ("mu", C.POINTER(R)),
                        ("n_v", C.c_uint16), ("n_temp", C.c_uint16)]

        class Clutch(C.Structure):
            _fields_ = [("faces", C.c_int), ("r_inner_m", R), ("r_outer_m", R),
                        ("pressure_law", C.c_int), ("piston_area_m2", R), ("spring_force_N", R),
                        ("pressure_lag_s", R), ("lock_slip_rpm", R), ("max_pressure_kPa", R),
                        ("max_speed_rpm", R)]

        class Friction(C.Structure):
            _fields_ = [("model", C.c_int), ("mu0", R), ("k_per_C", R), ("t_ref_C", R),
                        ("mu_min", R), ("mu_static", R), ("mu_kinetic", R),
                        ("v_stribeck_m_s", R), ("delta", R), ("viscous_s_per_m", R),
                        ("hersey_mixed", R), ("hersey_hydro", R), ("table", C.POINTER(MuTable))]

        class Thermal(C.Structure):
            _fields_ = [("mass_kg", R), ("cp_J_kgK", R), ("h_W_m2K", R), ("cool_area_m2", R),
                        ("rings", C.c_int), ("conductivity_W_mK", R), ("thickness_m", R),
                        ("warn_C", R), ("crit_C", R)]

        class Oil(C.Structure):
            _fields_ = [("temp_C", R), ("drag_gap_m", R), ("walther_a", R), ("walther_b", R),
                        ("density_kg_m3", R)]

        class Wear(C.Structure):
            _fields_ = [("coeff_m3_J", R), ("allowance_m", R)]

        class Params(C.Structure):
            _fields_ = [("clutch", Clutch), ("friction", Friction), ("thermal", Thermal),
                        ("oil", Oil), ("wear", Wear)]

        class ClutchIn(C.Structure):
            _fields_ = [("pressure_kPa", R), ("speed_in_rpm", R), ("speed_out_rpm", R),
                        ("oil_temp_C", R)]

        out_reals = ["pressure_kPa", "force_N", "contact_pressure_kPa", "speed_in_rpm",
                     "speed_out_rpm", "slip_rpm", "slip_rad_s", "sliding_speed_m_s", "mu",
                     "mu_static", "torque_Nm", "friction_torque_Nm", "drag_torque_Nm",
                     "capacity_Nm", "heat_W", "energy_engagement_J", "energy_total_J", "temp_C",
                     "temp_max_C", "hot_radius_m", "oil_temp_C", "eta_Pa_s", "hersey",
                     "wear_energy_J_m2", "wear_depth_m", "lining_remaining"]

        class Out(C.Structure):
            _fields_ = ([("state", C.c_int), ("regime", C.c_int)] + [(n, R) for n in out_reals]
                        + [("temp_warn", C.c_bool), ("temp_crit", C.c_bool),
                           ("input_fault", C.c_bool), ("engagements", C.c_uint32)])

        self.MuTable, self.Params, self.ClutchIn, self.Out = MuTable, Params, ClutchIn, Out
        self.sections = {"clutch": Clutch, "friction": Friction, "thermal": Thermal, "oil": Oil,
                         "wear": Wear}
        expect_sizes = [Params, Clutch, Friction, Thermal, Oil, Wear, MuTable]
        self.clutch_state_size = int(self.dll.wc_py_sizeof(7))
        self.clutch_temp_offset = int(self.dll.wc_py_offsetof(7))
        if self.dll.wc_py_sizeof(8) != C.sizeof(ClutchIn) or self.dll.wc_py_sizeof(9) != C.sizeof(Out):
            raise StudyError(f"{path}: wc_clutch_in_t/wc_out_t differ from the Python mirror "
                             "(header changed? update studies/clib.py)")
        if (self.dll.wc_py_offsetof(8) != Out.hot_radius_m.offset
                or self.dll.wc_py_offsetof(9) != Out.temp_warn.offset
                or self.dll.wc_py_offsetof(10) != Out.engagements.offset):
            raise StudyError(f"{path}: wc_out_t field offsets differ from the Python mirror")
        for i, st in enumerate(expect_sizes):
            if self.dll.wc_py_sizeof(i) != C.sizeof(st):
                raise StudyError(f"{path}: struct {st.__name__} is {self.dll.wc_py_sizeof(i)} bytes "
                                 f"in C but {C.sizeof(st)} in the Python mirror (header changed? "
                                 "update studies/clib.py)")
        offs = [Params.friction.offset, Params.thermal.offset, Params.oil.offset,
                Params.wear.offset, Friction.hersey_hydro.offset, Thermal.crit_C.offset,
                Clutch.max_speed_rpm.offset]
        for i, off in enumerate(offs):
            if self.dll.wc_py_offsetof(i) != off:
                raise StudyError(f"{path}: field offset {i} differs between C and the Python mirror")
        self._declare()

    def _declare(self) -> None:
        R, P = self.real, C.POINTER(self.Params)
        d = self.dll
        sig = {
            "wc_params_default": (None, [P]),
            "wc_params_validate": (C.c_int, [P, C.POINTER(C.c_int)]),
            "wc_field_name": (C.c_char_p, [C.c_int]),
            "wc_status_str": (C.c_char_p, [C.c_int]),
            "wc_contact_area_m2": (R, [R, R]),
            "wc_mean_radius_m": (R, [C.c_int, R, R]),
            "wc_axial_force_N": (R, [R, R, R]),
            "wc_contact_pressure_kPa": (R, [R, R]),
            "wc_rpm_to_rad_s": (R, [R]),
            "wc_sliding_speed_m_s": (R, [R, R]),
            "wc_torque_Nm": (R, [C.c_int, R, R, R]),
            "wc_friction_force_per_pair_N": (R, [R, C.c_int, R]),
            "wc_friction_force_total_N": (R, [R, C.c_int, R]),
            "wc_mu": (R, [C.POINTER(self.sections["friction"]), R, R]),
            "wc_mu_static": (R, [C.POINTER(self.sections["friction"]), R]),
            "wc_heat_W": (R, [R, R]),
            "wc_oil_viscosity_Pa_s": (R, [C.POINTER(self.sections["oil"]), R]),
            "wc_drag_torque_Nm": (R, [C.c_int, R, R, R, R, R]),
            "wc_hersey": (R, [R, R, R]),
            "wc_regime": (C.c_int, [C.POINTER(self.sections["friction"]), R]),
            "wc_radial_torque_Nm": (R, [P, C.c_int, R, R, C.POINTER(R), R]),
            "wc_clutch_init": (C.c_int, [C.c_void_p, P, R, C.POINTER(C.c_int)]),
            "wc_clutch_step": (C.c_int, [C.c_void_p, C.POINTER(self.ClutchIn),
                                         C.POINTER(self.Out)]),
        }
        for name, (res, args) in sig.items():
            if not hasattr(d, name):
                raise StudyError(f"{self.path} lacks {name} (library API changed?)")
            fn = getattr(d, name)
            fn.restype = res
            fn.argtypes = args

    # ------------------------------------------------------------------ parameters from an INI

    def params_from_config(self, cfg: configparser.ConfigParser | str | os.PathLike[str]):
        if not isinstance(cfg, configparser.ConfigParser):
            cfg = load_config(cfg)
        p = self.Params()
        self.dll.wc_params_default(C.byref(p))
        for sec, struct in self.sections.items():
            if not cfg.has_section(sec):
                continue
            sub = getattr(p, sec)
            names = {f[0]: f[1] for f in struct._fields_}
            for key, raw in cfg.items(sec):
                if key not in names or key == "table":
                    continue
                raw = raw.strip()
                if key == "pressure_law":
                    if raw not in PRESSURE_LAWS:
                        raise StudyError(f"clutch.pressure_law = '{raw}': expected "
                                         f"{'|'.join(PRESSURE_LAWS)}")
                    setattr(sub, key, PRESSURE_LAWS[raw])
                elif key == "model":
                    if raw not in FRICTION_MODELS:
                        raise StudyError(f"friction.model = '{raw}': expected "
                                         f"{'|'.join(FRICTION_MODELS)}")
                    setattr(sub, key, FRICTION_MODELS[raw])
                elif names[key] is C.c_int:
                    try:
                        setattr(sub, key, int(raw))
                    except ValueError:
                        raise StudyError(f"{sec}.{key} = '{raw}' is not an integer") from None
                else:
                    try:
                        setattr(sub, key, float(raw))
                    except ValueError:
                        raise StudyError(f"{sec}.{key} = '{raw}' is not a number") from None
        if p.friction.model == FRICTION_MODELS["table"]:
            raise StudyError("friction.model = table is not supported by the Python studies "
                             "(the table lives in C const data)")
        bad = C.c_int(0)
        st = self.dll.wc_params_validate(C.byref(p), C.byref(bad))
        if st != 0:
            raise StudyError(f"invalid parameters: {self.dll.wc_field_name(bad.value).decode()} "
                             f"({self.dll.wc_status_str(st).decode()})")
        return p


class ClutchModel:
    """A wc_clutch_t driven step by step (clutch-only step: speeds are inputs). The state is an
    opaque buffer of the C size; ring temperatures are read at the C offset of temp_C."""

    def __init__(self, lib: Lib, params, dt_s: float):  # type: ignore[no-untyped-def]
        self.lib = lib
        self.params = params  # kept alive: the C state points at it
        self.buf = C.create_string_buffer(lib.clutch_state_size)
        bad = C.c_int(0)
        st = lib.dll.wc_clutch_init(self.buf, C.byref(params), dt_s, C.byref(bad))
        if st != 0:
            raise StudyError(f"wc_clutch_init: {lib.dll.wc_field_name(bad.value).decode()} "
                             f"({lib.dll.wc_status_str(st).decode()})")
        self.rings = max(1, int(params.thermal.rings))
        self.inp = lib.ClutchIn()
        self.out = lib.Out()

    def step(self, pressure_kPa: float, speed_in_rpm: float, speed_out_rpm: float,
             oil_temp_C: float):  # type: ignore[no-untyped-def]
        self.inp.pressure_kPa, self.inp.speed_in_rpm = pressure_kPa, speed_in_rpm
        self.inp.speed_out_rpm, self.inp.oil_temp_C = speed_out_rpm, oil_temp_C
        st = self.lib.dll.wc_clutch_step(self.buf, C.byref(self.inp), C.byref(self.out))
        if st not in (0,):
            raise StudyError(f"wc_clutch_step: {self.lib.dll.wc_status_str(st).decode()}")
        return self.out

    def ring_temps_C(self) -> list[float]:
        arr = (self.lib.real * self.rings).from_buffer(self.buf, self.lib.clutch_temp_offset)
        return [float(x) for x in arr]


@lru_cache(maxsize=4)
def _load(path: str) -> Lib:
    return Lib(Path(path))


def load(path: str | os.PathLike[str] | None = None) -> Lib:
    """The library at --lib / $WETCLUTCH_PYLIB / build/lib/libwetclutch_py.so (cached)."""
    return _load(str(find_pylib(path).resolve()))
