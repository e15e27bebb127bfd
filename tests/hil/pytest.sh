#!/bin/bash
# Runs the HIL pytest suite (tests/hil/test_*.py) against vcan0 and writes RESULTS/junit.xml and
# RESULTS/pytest.log. Used inside the QEMU guest (tests/hil/vm/run.sh) and natively where the
# host kernel has SocketCAN (tests/hil/tier.sh). Extra arguments go to pytest (e.g. -k flood).
set -uo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
RES=${1:?usage: pytest.sh RESULTS_DIR [pytest args...]}; shift
PY=${PY:-$ROOT/.venv/bin/python}
mkdir -p "$RES"
cd "$ROOT"
export PYTHONDONTWRITEBYTECODE=1 MPLBACKEND=Agg
"$PY" -m pytest -p no:cacheprovider -v -rfEsP --durations=0 \
    --junitxml="$RES/junit.xml" -o junit_suite_name=hil "$@" tests/hil 2>&1 | tee "$RES/pytest.log"
exit "${PIPESTATUS[0]}"
