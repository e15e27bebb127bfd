#!/usr/bin/env python3
"""Renders the targets table of docs/performance.md from the raw outputs of the measurements:
build/arm/size-report.txt (make cross), build/arm/test-arm.log (make test-arm), build/bench.txt
(make bench). With --update FILE the table between the markers
    <!-- perf-table:begin --> ... <!-- perf-table:end -->
is replaced in place; otherwise it is printed.

usage: perf_table.py --build build [--update docs/performance.md]
"""
import argparse
import os
import re
import sys

from budgets import BUDGETS


def read_kv(path):
    out = {}
    if not os.path.exists(path):
        return out
    with open(path, encoding='utf-8') as fh:
        for line in fh:
            m = re.match(r'^([A-Za-z0-9_]+):\s*(.*)$', line.rstrip('\n'))
            if m and m.group(1) not in out:  # first occurrence wins (the full-library stack line)
                out[m.group(1)] = m.group(2)
    return out


def num(text):
    m = re.match(r'\s*([-+0-9.eE]+)', text or '')
    return float(m.group(1)) if m else None


def verdict(value, limit, lower_is_better=True, unit=''):
    if value is None:
        return 'not measured'
    ok = value <= limit if lower_is_better else value >= limit
    if ok:
        return 'met'
    diff = value - limit if lower_is_better else limit - value
    return f'**missed by {diff:,.0f}{unit}** ({value / limit:.2f}x)'


def main():
    B = BUDGETS
    ap = argparse.ArgumentParser()
    ap.add_argument('--build', default='build')
    ap.add_argument('--update')
    a = ap.parse_args()
    size = read_kv(os.path.join(a.build, 'arm', 'size-report.txt'))
    bench = read_kv(os.path.join(a.build, 'bench.txt'))
    golden_max, golden_ok = None, None
    log = os.path.join(a.build, 'arm', 'test-arm.log')
    if os.path.exists(log):
        text = open(log, encoding='utf-8').read()
        errs = [float(x) for x in re.findall(r'max relative error ([-+0-9.e]+)', text)]
        golden_max = max(errs) if errs else None
        golden_ok = 'golden test passed' in text
    rows = []

    def row(name, value, shown, target, v, cmd):
        rows.append(f'| {name} | {shown if value is not None else "n/a"} | {target} | {v} | `{cmd}` |')

    v = num(size.get('lib_flash_B'))
    row('library flash (text+rodata+data, all objects)', v, f'{v:,.0f} B' if v else '', f"<= {B['lib_flash_B'] // 1024} KiB ({B['lib_flash_B']:,} B)",
        verdict(v, B['lib_flash_B'], unit=' B'), 'make cross: lib_flash_B')
    v = num(size.get('fw_min_flash_B'))
    row('minimal lumped-only image incl. libm/libc and start-up', v, f'{v:,.0f} B' if v else '', f"<= {B['fw_min_flash_B'] // 1024} KiB ({B['fw_min_flash_B']:,} B)",
        verdict(v, B['fw_min_flash_B'], unit=' B'), 'make cross: fw_min_flash_B')
    v = num(size.get('sizeof_wc_clutch_t_rings1_B'))
    row('state, lumped (`wc_clutch_t`, WC_MAX_RINGS=1)', v, f'{v:.0f} B' if v else '', f"<= {B['state_lumped_B']} B",
        verdict(v, B['state_lumped_B'], unit=' B'), 'make cross: sizeof_wc_clutch_t_rings1_B')
    v = num(size.get('sizeof_wc_clutch_t_rings16_B'))
    row('state, 16 rings (`wc_clutch_t`, WC_MAX_RINGS=16)', v, f'{v:.0f} B' if v else '', f"<= {B['state_rings16_B']} B",
        verdict(v, B['state_rings16_B'], unit=' B'), 'make cross: sizeof_wc_clutch_t_rings16_B')
    v = num(size.get('stack_worst_public_B'))
    row('worst-case stack of any public function (static, call graph)', v, f'{v:.0f} B' if v else '', f"<= {B['stack_public_B']} B",
        verdict(v, B['stack_public_B'], unit=' B'), 'make cross: stack_worst_public_B')
    h = size.get('heap_stdio_symbols')
    row('heap / stdio symbols linked', h, h, 'none', 'met' if h == 'none' else '**FOUND**',
        'make cross: heap_stdio_symbols')
    v = num(bench.get('step_instructions_lumped'))
    row('instructions per lumped step (x86-64, -O2, callgrind)', v, f'{v:,.0f}' if v else '', f"<= {B['step_instructions_lumped']:,}",
        verdict(v, B['step_instructions_lumped']), 'make bench: step_instructions_lumped')
    v = num(bench.get('step_instructions_rings16'))
    row('instructions per 16-ring step (x86-64, -O2, callgrind)', v, f'{v:,.0f}' if v else '', f"<= {B['step_instructions_rings16']:,}",
        verdict(v, B['step_instructions_rings16']), 'make bench: step_instructions_rings16')
    v = num(bench.get('offline_steps_per_s'))
    row('offline replay throughput (default config, 8 rings)', v, f'{v / 1e6:.2f} M steps/s' if v else '',
        f">= {B['offline_steps_per_s'] / 1e6:g} M steps/s", verdict(v, B['offline_steps_per_s'], lower_is_better=False), 'make bench: offline_steps_per_s')
    v = num(bench.get('rt_lateness_p99_us'))
    b = num(bench.get('rt_baseline_p99_us'))
    load = bench.get('rt_loadavg_before', '?')
    lat = B['rt_lateness_p99_us']
    rv = verdict(v, lat, unit=' us')
    if v is not None and v > lat and b is not None and b > lat:
        rv = (f'**not decidable here**: the machine was not idle (load {load}); a loop that only sleeps '
              f'had p99 {b:,.0f} us by itself')
    row('real-time p99 lateness, 1 ms loop, socketcand, 30 s', v, f'{v:,.0f} us' if v is not None else '',
        f'<= {lat} us on an idle machine', rv, 'make bench: rt_lateness_p99_us')
    row('host vs Cortex-M4F, every step of the golden scenarios', golden_max,
        f'max {golden_max:.1e} of full scale' if golden_max is not None else '', f"<= {B['golden_max_rel_err']:g} of full scale",
        'met' if golden_ok else '**FAILED**', 'make test-arm')
    table = '\n'.join(['| figure | measured | target | verdict | from |', '|---|---:|---|---|---|'] + rows)
    if not a.update:
        print(table)
        return 0
    with open(a.update, encoding='utf-8') as fh:
        doc = fh.read()
    begin, end = '<!-- perf-table:begin -->', '<!-- perf-table:end -->'
    if begin not in doc or end not in doc:
        print(f'perf_table: markers not found in {a.update}', file=sys.stderr)
        return 1
    pre, rest = doc.split(begin, 1)
    _, post = rest.split(end, 1)
    with open(a.update, 'w', encoding='utf-8') as fh:
        fh.write(pre + begin + '\n' + table + '\n' + end + post)
    print(f'perf_table: updated {a.update}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
