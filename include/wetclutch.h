/// wetclutch -- multi-disc wet-clutch model library (umbrella header).
///
/// C99, allocation-free, no stdio, no static mutable data, every loop bounded by a compile-time
/// constant. float by default (-DWC_REAL_DOUBLE for double). Link: -lwetclutch -lm.
///
///   wc_config.h   configuration macros, wc_real_t, wc_status_t, state/regime enums
///   wc_params.h   parameter structs (INI sections/keys), defaults, validation, field names
///   wc_formulas.h pure helpers: one function per formula of the paper (area, Rm, torque, mu laws, ...)
///   wc_clutch.h   the clutch model: state, clutch-only step, steady-state solver
///   wc_engage.h   engagement dynamics (inertia_stop / two_inertia / speed_controlled rigs)
#ifndef WETCLUTCH_H
#define WETCLUTCH_H

#define WC_VERSION_MAJOR 1
#define WC_VERSION_MINOR 0

#include "wc_config.h"
#include "wc_params.h"
#include "wc_formulas.h"
#include "wc_clutch.h"
#include "wc_engage.h"

#endif // WETCLUTCH_H
