# Shared by scripts/run.sh and scripts/test.sh (sourced, not run).
#
# System packages a bare Debian 12 needs, derived rather than guessed: the test in
# tests/container/test_bare_debian.py runs both README commands in a debootstrap minbase
# container and checks with ldd that every shared library the venv's binaries load is present.
#   chromium     PDF reports (app.views.report prints the HTML report with it through Playwright) and
#                the browser tests (Playwright drives /usr/bin/chromium; it cannot download one)
#   libatomic1   Playwright's bundled node links libatomic.so.1 (ldd), which chromium does not
#                bring with --no-install-recommends
#   postgresql   the store's tests also run against a throwaway PostgreSQL server
#   libgomp1 libquadmath0   pinocchio's wheels (pin, cmeel-*: the tests' independent dynamics)
#                link libgomp.so.1 and libquadmath.so.0 (ldd), absent from a minbase Debian
#   poppler-utils   pdftotext: the report test reads page 1 of the PDF as text
#   podman runc debootstrap   the container tests (rootful podman with vfs storage)

runtime_apt_packages() {
    python3 -c 'import ensurepip, venv' 2>/dev/null || echo python3-venv
    echo chromium libatomic1 ca-certificates
}

test_apt_packages() {
    runtime_apt_packages
    echo postgresql libgomp1 libquadmath0 poppler-utils
    [[ "${EXOCRUTCH_CONTAINER_TESTS:-1}" == 0 ]] || echo podman runc debootstrap
}

# Install the Debian packages given that are missing (as root); nothing when all are there.
ensure_apt_packages() {
    local missing=() pkg
    for pkg in "$@"; do
        dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed' \
            || missing+=("$pkg")
    done
    ((${#missing[@]})) || return 0
    echo "== apt-get install ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

# Compile the engine's kernels (numba, cache=True; MODEL.md N-J14) into numba's cache, in one
# process with the Python $1: the first analysis on a fresh clone would else compile them
# (~20 s alone, past the server's 30 s compute limit on a loaded machine), and every worker and
# server a test starts would compile them at once. Later runs load them from the cache (~1 s).
# The three analyses reach every kernel: the defaults, the lumbar actuator under the time-optimal
# time law, and a drive whose checks fail (the sizing's failing-check kernels).
warm_kernels() {
    echo "== the engine's compiled kernels"
    "$1" - <<'PY'
from app.cli.commands import main

for extra in (
    [],
    ["--preset", "lumbar actuator", "--set", "options.stage2_time_law=time_optimal"],
    ["--set", "drives.preset=mina-v2"],
):
    if main(["analyze", *extra, "-o", "/dev/null"]) != 0:
        raise SystemExit(f"the warm-up analysis {extra} failed")
PY
}

# Make .venv and install exactly the versions of the lock file $1, then ExoCrutch itself
# (editable, --no-deps: the lock already holds every dependency).
ensure_venv() {
    python3 -c 'import sys; sys.exit(sys.version_info < (3, 11) and f"need Python 3.11+: {sys.version}")'
    [ -x .venv/bin/python ] || python3 -m venv .venv
    echo "== pip install -r $1"
    .venv/bin/python -m pip install -q -r "$1"
    .venv/bin/python -m pip install -q --no-deps -e .
    # The project's own modules byte-compiled once: under PYTHONDONTWRITEBYTECODE=1 (set on
    # some machines, this one among them) Python never caches them, and every process
    # (servers, their workers, the CLI) compiled them again (import app.main 3.0 -> 2.4 s).
    .venv/bin/python -m compileall -q engine app tests bench >/dev/null
}
