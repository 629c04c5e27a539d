#!/usr/bin/env bash
# Install ExoCrutch into .venv (editable) and start it with its defaults: the page and the REST
# API at http://127.0.0.1:8000, the 3-D scene (viser) on port 8080.
#
#   bash scripts/run.sh [exocrutch serve arguments]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/python -m pip install -q -e .
exec .venv/bin/exocrutch serve "$@"
