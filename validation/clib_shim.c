/* Layout probe linked into build/lib/libwetclutch_py.so (mk/validate.mk) next to the lib sources.
 *
 * The Python binding (host/src/wetclutch/studies/clib.py) mirrors the library's parameter structs
 * with ctypes. These functions report the C compiler's sizes and offsets so the binding can refuse
 * to run when the header and its mirror disagree, instead of silently passing garbage. */
#include <stddef.h>

#include "wetclutch.h"

size_t wc_py_sizeof_real(void);
size_t wc_py_sizeof(int which);
size_t wc_py_offsetof(int which);

size_t wc_py_sizeof_real(void) { return sizeof(wc_real_t); }

size_t wc_py_sizeof(int which)
{
    switch (which) {
    case 0: return sizeof(wc_params_t);
    case 1: return sizeof(wc_clutch_params_t);
    case 2: return sizeof(wc_friction_params_t);
    case 3: return sizeof(wc_thermal_params_t);
    case 4: return sizeof(wc_oil_params_t);
    case 5: return sizeof(wc_wear_params_t);
    case 6: return sizeof(wc_mu_table_t);
    case 7: return sizeof(wc_clutch_t);
    case 8: return sizeof(wc_clutch_in_t);
    case 9: return sizeof(wc_out_t);
    case 10: return sizeof(wc_steady_in_t);
    case 11: return sizeof(wc_steady_out_t);
    default: return 0;
    }
}

size_t wc_py_offsetof(int which)
{
    switch (which) {
    case 0: return offsetof(wc_params_t, friction);
    case 1: return offsetof(wc_params_t, thermal);
    case 2: return offsetof(wc_params_t, oil);
    case 3: return offsetof(wc_params_t, wear);
    case 4: return offsetof(wc_friction_params_t, hersey_hydro);
    case 5: return offsetof(wc_thermal_params_t, crit_C);
    case 6: return offsetof(wc_clutch_params_t, max_speed_rpm);
    case 7: return offsetof(wc_clutch_t, temp_C);
    case 8: return offsetof(wc_out_t, hot_radius_m);
    case 9: return offsetof(wc_out_t, temp_warn);
    case 10: return offsetof(wc_out_t, engagements);
    default: return 0;
    }
}
