/* Layout probe linked into build/lib/libwetclutch_py.so (mk/validate.mk) next to the lib sources.
 *
 * The Python binding (host/src/wetclutch/studies/clib.py) builds its ctypes structs from the parameter
 * and output tables (build/gen/wc_params.json). These functions report the C compiler's sizes and
 * offsets, expanded from the same tables, so the binding refuses to run when they disagree instead of
 * passing garbage. Parameter offsets come from the library's own wc_param_info(). */
#include <stddef.h>

#include "wetclutch.h"

size_t wc_py_sizeof_real(void);
size_t wc_py_sizeof(int which);
size_t wc_py_out_offsetof(int index);

size_t wc_py_sizeof_real(void) { return sizeof(wc_real_t); }

/* Sizes by index: the order of clib.SIZES. */
size_t wc_py_sizeof(int which)
{
    switch (which) {
    case 0: return sizeof(wc_params_t);
    case 1: return sizeof(wc_rig_params_t);
    case 2: return sizeof(wc_mu_table_t);
    case 3: return sizeof(wc_clutch_t);
    case 4: return sizeof(wc_clutch_in_t);
    case 5: return sizeof(wc_out_t);
    case 6: return sizeof(wc_steady_in_t);
    case 7: return sizeof(wc_steady_out_t);
    case 8: return sizeof(wc_param_info_t);
    default: return 0;
    }
}

#define X_OUT_OFF_(name, kind, ctype, unit, doc) offsetof(wc_out_t, name),
static const size_t out_offsets[] = {WC_OUTPUTS(X_OUT_OFF_)};

/* Offset of the index-th field of wc_out_t in table order; (size_t)-1 past the end. */
size_t wc_py_out_offsetof(int index)
{
    if (index < 0 || (size_t)index >= sizeof out_offsets / sizeof out_offsets[0]) {
        return (size_t)-1;
    }
    return out_offsets[index];
}
