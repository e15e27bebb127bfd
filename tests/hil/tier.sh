#!/bin/bash
# The HIL tier (make test-hil): runs tests/hil on a real vcan0, natively where the host kernel has
# SocketCAN, otherwise in the QEMU guest of tests/hil/vm/run.sh; then checks the junit XML.
# HIL_MODE=auto|native|vm (default auto). Fails on a missing/invalid XML, zero tests, any
# failure, error or skip (a skipped HIL test would hide the product's main path).
set -uo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
BUILD=${BUILD:-$ROOT/build}
RES=$BUILD/hil/results
PY=${PY:-$ROOT/.venv/bin/python}
MODE=${HIL_MODE:-auto}
CHANNEL=vcan0

native_ok() {  # the host kernel has AF_CAN and vcan0 exists or can be created
    "$PY" -c 'import socket; socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()' 2>/dev/null || return 1
    if ! ip link show "$CHANNEL" >/dev/null 2>&1; then
        { modprobe vcan 2>/dev/null; ip link add dev "$CHANNEL" type vcan; } >/dev/null 2>&1 || return 1
    fi
    ip -details link show "$CHANNEL" 2>/dev/null | grep -qw vcan || return 1
    ip link set "$CHANNEL" up >/dev/null 2>&1 || ip link show "$CHANNEL" | grep -q '<.*UP' || return 1
}

if [[ "$MODE" == auto ]]; then
    if native_ok; then MODE=native; else MODE=vm; fi
fi
t0=$(date +%s)
case "$MODE" in
    native)
        native_ok || { echo "HIL: FAILED: HIL_MODE=native but no usable SocketCAN $CHANNEL here" >&2; exit 1; }
        echo "HIL: host kernel $(uname -r) has SocketCAN: running the suite natively on $CHANNEL"
        mkdir -p "$RES" && find "$RES" -mindepth 1 -delete
        ip -details link show "$CHANNEL" > "$RES/vcan0.txt" 2>&1
        uname -a > "$RES/guest_uname.txt"
        bash "$ROOT/tests/hil/pytest.sh" "$RES" "$@"; rc=$?
        where="natively on the host kernel $(uname -r)"
        ;;
    vm)
        echo "HIL: host kernel $(uname -r) has no usable SocketCAN: running the suite in the QEMU guest"
        if [[ $# -gt 0 ]]; then
            bash "$ROOT/tests/hil/vm/run.sh" -q -- bash "$ROOT/tests/hil/pytest.sh" "$RES" "$@"; rc=$?
        else
            bash "$ROOT/tests/hil/vm/run.sh" -q; rc=$?
        fi
        where="inside the QEMU guest (kernel $(cut -d' ' -f3 "$RES/guest_uname.txt" 2>/dev/null || echo '?'))"
        ;;
    *) echo "HIL: HIL_MODE must be auto, native or vm (got '$MODE')" >&2; exit 2 ;;
esac
t1=$(date +%s)

echo "---- HIL pytest summary ($where) ----"
if [[ -f "$RES/pytest.log" ]]; then
    grep -E '^(PASSED|FAILED|ERROR|SKIPPED|XFAIL|XPASS) |^=+ .*(passed|failed|error|skipped|no tests ran).* =+$' "$RES/pytest.log" | tail -n 60
    # what the tests reported about the guest (stalls, repeated runs, unchecked energies)
    grep -E '^NOTE' "$RES/pytest.log" | sort | uniq -c | sed 's/^ */HIL: /' | head -n 20
fi
if [[ -s "$RES/vcan0.txt" ]]; then
    echo "HIL: tests ran on a real vcan0 $where:"
    sed 's/^/HIL:   /' "$RES/vcan0.txt"
fi
[[ -f "$RES/vm_times.txt" ]] && echo "HIL: VM $(cat "$RES/vm_times.txt")"
echo "HIL: tier wall time $((t1 - t0)) s"

"$PY" - "$RES/junit.xml" "$rc" <<'PYEOF'
import sys
import xml.etree.ElementTree as ET
path, rc = sys.argv[1], int(sys.argv[2])
try:
    root = ET.parse(path).getroot()
except (OSError, ET.ParseError) as exc:
    print(f"HIL: FAILED: no valid junit XML ({exc}); the suite exit status was {rc}", file=sys.stderr)
    sys.exit(1)
suites = [root] if root.tag == "testsuite" else root.findall("testsuite")
tot = {k: sum(int(s.get(k, 0)) for s in suites) for k in ("tests", "failures", "errors", "skipped")}
print(f"HIL: junit {path}: {tot['tests']} tests, {tot['failures']} failures, {tot['errors']} errors, {tot['skipped']} skipped")
bad = []
if tot["tests"] == 0:
    bad.append("zero tests ran")
if tot["failures"] or tot["errors"]:
    bad.append(f"{tot['failures']} failures and {tot['errors']} errors")
if tot["skipped"]:
    bad.append(f"{tot['skipped']} skipped (the HIL tier must not skip)")
if rc != 0 and not bad:
    bad.append(f"the suite exited with status {rc}")
if bad:
    # The failures' own messages last, where a CI log's tail shows them.
    for case in root.iter("testcase"):
        for kind in ("failure", "error"):
            for el in case.findall(kind):
                text = (el.get("message") or "").strip()
                body = (el.text or "").strip().splitlines()
                where = [ln for ln in body if ln.startswith(("E ", "E\t"))][:12]
                print(f"HIL: {kind.upper()} {case.get('classname')}::{case.get('name')}: {text[:600]}",
                      file=sys.stderr)
                for ln in where:
                    print(f"HIL:   {ln[:300]}", file=sys.stderr)
    print("HIL: FAILED: " + "; ".join(bad), file=sys.stderr)
    sys.exit(1)
print("HIL: tier passed")
PYEOF
