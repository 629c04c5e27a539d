#!/usr/bin/env bash
# Install ExoCrutch into .venv (editable, with the exact versions of requirements.lock) and start
# it with its defaults: the page and the REST API at http://127.0.0.1:8000, the 3-D scene (viser)
# on port 8080.
#
#   bash scripts/run.sh [exocrutch serve arguments]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/lib.sh

ensure_apt_packages $(runtime_apt_packages)
ensure_venv requirements.lock
warm_kernels .venv/bin/python
exec .venv/bin/exocrutch serve "$@"
