#!/usr/bin/env bash
# Install ExoCrutch into .venv (editable) and start it with its defaults: the page and the REST
# API at http://127.0.0.1:8000, the 3-D scene (viser) on port 8080.
#
#   bash scripts/run.sh [exocrutch serve arguments]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

# Debian's python3 ships venv separately: install it (as root) when it is missing.
if ! python3 -c 'import ensurepip, venv' 2>/dev/null; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv
fi
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/python -m pip install -q -e .
exec .venv/bin/exocrutch serve "$@"
