#!/usr/bin/env bash
# Install everything the test suite needs and run all of it: lint, unit, API, browser and
# container tests. Written for a fresh Debian 12 machine where it runs as root with Python 3.11;
# the system steps are skipped when their results are already there, so reruns are fast.
# Python packages come from requirements-test.lock (exact versions).
#
#   bash scripts/test.sh [pytest arguments]
#   EXOCRUTCH_CONTAINER_TESTS=0 bash scripts/test.sh ...   without podman (and its tests)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/lib.sh

ensure_apt_packages $(test_apt_packages)
ensure_venv requirements-test.lock

echo "== ruff check . && ruff format --check ."
.venv/bin/ruff check .
.venv/bin/ruff format --check .

echo "== pytest"
marks=()
[[ "${EXOCRUTCH_CONTAINER_TESTS:-1}" == 0 ]] && marks=(-m "not container")
status=0
.venv/bin/python -m pytest -q "${marks[@]}" "$@" || status=$?
if ((status == 5)); then
    echo "pytest collected no tests: that is a failure" >&2
    status=1
fi
exit "$status"
