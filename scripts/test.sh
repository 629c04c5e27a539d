#!/usr/bin/env bash
# Install everything the test suite needs and run all of it: lint, unit, API, browser and
# container tests. Written for a fresh Debian 12 machine where it runs as root with Python 3.11;
# the system steps are skipped when their results are already there, so reruns are fast.
# Python packages come from requirements-test.lock (exact versions).
#
#   bash scripts/test.sh [pytest arguments]
#   EXOCRUTCH_CONTAINER_TESTS=0 bash scripts/test.sh ...   without podman (and its tests)
#   EXOCRUTCH_TEST_WORKERS=1 bash scripts/test.sh ...      in one process (default: 2, xdist)
#
# The CI budget (docs/performance.md): pytest runs on EXOCRUTCH_TEST_WORKERS xdist workers,
# grouped as tests/conftest.py says; without arguments the container tests (mostly apt and pip
# inside podman) run as a second pytest beside them and their status counts as well.
# A skipped test fails (EXOCRUTCH_SKIPS_FAIL=1, tests/conftest.py) unless it is marked may_skip;
# no test collected (pytest's exit code 5) fails too.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/lib.sh

ensure_apt_packages $(test_apt_packages)
ensure_venv requirements-test.lock

echo "== ruff check . && ruff format --check ."
.venv/bin/ruff check .
.venv/bin/ruff format --check .

warm_kernels .venv/bin/python

export EXOCRUTCH_SKIPS_FAIL=1
workers=${EXOCRUTCH_TEST_WORKERS:-2}
xdist=(-p no:xdist)
((workers > 1)) && xdist=(-n "$workers" --dist loadgroup)

# pytest's exit status, with "collected no tests" (5) a failure: run_pytest ARGS...
run_pytest() {
    local status=0
    .venv/bin/python -m pytest -q "$@" || status=$?
    if ((status == 5)); then
        echo "pytest collected no tests: that is a failure" >&2
        status=1
    fi
    return "$status"
}

marks=()
beside=
if [[ "${EXOCRUTCH_CONTAINER_TESTS:-1}" == 0 ]]; then
    marks=(-m "not container")
elif (($# == 0)); then
    marks=(-m "not container")
    beside=$(mktemp -d)
    echo "== pytest tests/container (beside the rest, output in $beside/log)"
    run_pytest -p no:xdist tests/container >"$beside/log" 2>&1 &
    beside_pid=$!
    trap 'kill "$beside_pid" 2>/dev/null || true' EXIT
fi

echo "== pytest ${xdist[*]}"
status=0
run_pytest "${xdist[@]}" "${marks[@]}" "$@" || status=$?
if [[ -n "$beside" ]]; then
    container_status=0
    wait "$beside_pid" || container_status=$?
    trap - EXIT
    echo "== pytest tests/container (ran beside the rest): exit status $container_status"
    cat "$beside/log"
    rm -rf "$beside"
    ((status)) || status=$container_status
fi
exit "$status"
