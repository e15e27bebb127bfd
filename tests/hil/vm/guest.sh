#!/bin/sh
# PID 1 of the HIL guest after switch_root (the host's own userland, read-only over 9p).
# Brings up vcan0, runs RES/cmd.sh (written by run.sh) and leaves its exit status in
# RES/exit_status, then powers the guest off. Everything the host needs goes into RES.
res="$1"
export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
export HOME=/tmp TMPDIR=/tmp MPLCONFIGDIR=/tmp/mpl PYTHONDONTWRITEBYTECODE=1 MPLBACKEND=Agg
poweroff_now() { sync; echo o > /proc/sysrq-trigger; sleep 30 2>/dev/null; }
echo "HIL-GUEST: up, kernel $(uname -r), $(nproc) cpus, uptime $(cut -d' ' -f1 /proc/uptime) s"
ip link set lo up
if ! ip link add dev vcan0 type vcan || ! ip link set vcan0 up; then
    echo "HIL-GUEST: FATAL: cannot create vcan0"
    echo 125 > "$res/exit_status"
    poweroff_now
fi
ip -details link show vcan0 > "$res/vcan0.txt" 2>&1
echo "HIL-GUEST: vcan0 ready: $(ip -details link show vcan0 | tr -s ' \n' ' ')"
uname -a > "$res/guest_uname.txt"
# shellcheck disable=SC1090,SC1091
. "$res/env.sh"
cd "$WC_ROOT" || { echo 125 > "$res/exit_status"; poweroff_now; }
start=$(cut -d' ' -f1 /proc/uptime)
timeout -k 5 "$WC_GUEST_TIMEOUT_S" /bin/sh "$res/cmd.sh"
rc=$?
end=$(cut -d' ' -f1 /proc/uptime)
[ $rc -eq 124 ] && echo "HIL-GUEST: command timed out after $WC_GUEST_TIMEOUT_S s (guest clock)"
echo "HIL-GUEST: command exit status $rc, ran from uptime $start s to $end s"
echo "$rc" > "$res/exit_status.tmp" && mv "$res/exit_status.tmp" "$res/exit_status"
poweroff_now
