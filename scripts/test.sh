#!/usr/bin/env bash
# Install everything the test suite needs and run all of it: lint, unit, API, browser and
# container tests. Written for a fresh Debian 12 machine where it runs as root with Python 3.11;
# the system steps are skipped when their results are already there, so reruns are fast.
#
#   bash scripts/test.sh [pytest arguments]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

# Debian packages: chromium for the browser tests (Playwright drives /usr/bin/chromium; it cannot
# download a browser of its own here); podman, runc and debootstrap for the container test,
# which makes its own base image (tests/container/build_base.sh). Rootful podman with vfs
# storage needs neither buildah, fuse-overlayfs, slirp4netns nor uidmap. postgresql: the store's
# tests start a throwaway server of it (tests/test_store.py).
apt_packages=(chromium podman runc debootstrap ca-certificates postgresql)
python3 -c 'import ensurepip, venv' 2>/dev/null || apt_packages+=(python3-venv)

missing=()
for pkg in "${apt_packages[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed' \
        || missing+=("$pkg")
done
if ((${#missing[@]})); then
    echo "== apt-get install ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

python3 -c 'import sys; sys.exit(sys.version_info < (3, 11) and f"need Python 3.11+: {sys.version}")'
[ -x .venv/bin/python ] || python3 -m venv .venv
echo "== pip install -e '.[test]'"
.venv/bin/python -m pip install -q -e '.[test]'

echo "== ruff check ."
.venv/bin/ruff check .

echo "== pytest"
status=0
.venv/bin/python -m pytest -q "$@" || status=$?
if ((status == 5)); then
    echo "pytest collected no tests: that is a failure" >&2
    status=1
fi
exit "$status"
