"""The footprint and speed budgets of the library, in one place: `make cross` (arm/size_report.py,
arm/stack_report.py), `make bench` (bench/bench.py) and the table of docs/performance.md
(bench/perf_table.py) all read them from here. A budget missed is reported as MISSED by the tools;
only the heap/stdio check and an unbounded stack fail the build."""

BUDGETS = {
    # Cortex-M4F -Os (arm-none-eabi-gcc, newlib-nano)
    "lib_flash_B": 24 * 1024,          # every library object: text + rodata + data
    "fw_min_flash_B": 16 * 1024,       # the minimal lumped-only firmware image, libm/libc included
    "state_lumped_B": 128,             # sizeof(wc_clutch_t) at WC_MAX_RINGS=1
    "state_rings16_B": 512,            # sizeof(wc_clutch_t) at WC_MAX_RINGS=16
    "stack_public_B": 512,             # worst stack of any public function, through the call graph
    # x86-64 gcc -O2, callgrind, default parameters
    "step_instructions_lumped": 600,
    "step_instructions_rings16": 4500,
    "offline_steps_per_s": 2.0e6,      # at least (default.ini, 8 rings)
    "rt_lateness_p99_us": 200,         # on an idle machine
    "golden_max_rel_err": 1e-4,        # host vs Cortex-M4F, of full scale
}
