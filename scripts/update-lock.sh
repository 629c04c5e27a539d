#!/usr/bin/env bash
# Refresh the lock files from pyproject.toml's ranges, then run the whole test suite on them.
#
#   bash scripts/update-lock.sh                     every package to its newest allowed release
#   bash scripts/update-lock.sh --upgrade-package numpy     only numpy (and what it needs)
#
# requirements.lock: the runtime dependencies (scripts/run.sh, the Dockerfile);
# requirements-test.lock: runtime + the `test` extra, held to the same runtime versions.
# Both are resolved for CPython 3.11 on x86_64 Linux with uv, installed into a throwaway venv.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

tools=$(mktemp -d)
trap 'rm -rf "$tools"' EXIT
python3 -m venv "$tools" && "$tools/bin/python" -m pip install -q 'uv>=0.9'
# uv keeps the versions already in the output file unless told to upgrade them.
(($#)) || set -- --upgrade
compile=("$tools/bin/uv" pip compile pyproject.toml --quiet --no-header --annotation-style line
         --python-version 3.11 --python-platform x86_64-unknown-linux-gnu "$@")
"${compile[@]}" -o requirements.lock
"${compile[@]}" --extra test -c requirements.lock -o requirements-test.lock
git --no-pager diff --stat -- requirements.lock requirements-test.lock
bash scripts/test.sh
