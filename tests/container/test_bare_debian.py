"""The README's two commands on a bare Debian 12, as a new user runs them.

A debootstrap minbase Debian 12 (python3-venv, git, ca-certificates: ``build_base.sh``) gets a
clean clone of this repository (its committed state). Inside it, as root:

1. ``bash scripts/run.sh`` installs from ``requirements.lock`` and starts the app; the page,
   ``/api/v1/health`` and the 3-D scene must answer.
2. ``bash scripts/test.sh <smoke subset>`` installs the Debian packages and
   ``requirements-test.lock`` and runs the lock check plus one engine, one API and one browser
   test (the whole suite runs once, on the host; a second full run would double CI's time).
   ``EXOCRUTCH_BARE_DEBIAN_SUITE=full`` runs the whole suite there instead (by hand, not in CI:
   ~30 min more; the container tests themselves excepted, podman does not nest here).
3. Every shared library that the venv's compiled modules, Playwright's node driver and Chromium
   load is found (``ldd``): the apt list in ``scripts/lib.sh`` is complete.

The host's pip and apt download caches are mounted to save downloads; they change no version.
"""

import os
import re
import shutil
import subprocess
import time
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest
from container_helpers import (
    BASE_IMAGE,
    ROOT,
    build_base,
    host_ca_bundle,
    host_pip_conf,
    http,
    podman,
)

#: "full": the whole suite in the container instead of SMOKE (module doc).
FULL = os.environ.get("EXOCRUTCH_BARE_DEBIAN_SUITE") == "full"
pytestmark = [pytest.mark.container, pytest.mark.slow, pytest.mark.timeout(7200 if FULL else 2400)]

SMOKE = [
    "tests/test_lock.py",
    "tests/engine/test_stage2.py::test_coefficients_reproduce_eq25",
    "tests/api/test_api_analysis.py::test_analysis_is_the_engine_result",
    "tests/browser/test_app.py::test_page_loads_without_console_errors",
]
CHECKOUT = "/root/exocrutch"
CA = "/etc/ssl/certs/host-ca.crt"


@pytest.fixture(scope="module")
def debian(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[str, Path]]:
    """A running bare Debian 12 container with a clean clone in CHECKOUT; (name, log folder)."""
    if shutil.which("podman") is None:
        pytest.skip("podman is not installed (scripts/test.sh installs it)")
    logs = tmp_path_factory.mktemp("bare-debian")
    build_base(logs / "base.log")
    name = f"exocrutch-bare-{uuid.uuid4().hex[:8]}"
    run = [
        "run",
        "--detach",
        "--name",
        name,
        "--network",
        "host",
        "-v",
        f"{ROOT}:/src:ro",
        "-e",
        "DEBIAN_FRONTEND=noninteractive",
    ]
    for cache, mount in (
        (Path.home() / ".cache/pip", "/root/.cache/pip"),
        (Path("/var/cache/apt/archives"), "/var/cache/apt/archives"),
    ):
        if cache.is_dir():
            run += ["-v", f"{cache}:{mount}"]
    if (ca := host_ca_bundle()) is not None:
        run += ["-v", f"{ca}:{CA}:ro", "-e", f"PIP_CERT={CA}"]
    if conf := host_pip_conf():
        (logs / "pip.conf").write_text(conf)
        run += ["-v", f"{logs / 'pip.conf'}:/etc/pip.conf:ro"]
    try:
        started = podman(*run, BASE_IMAGE, "sleep", "infinity")
        assert started.returncode == 0, f"podman run failed: {started.stderr}"
        clone = inside(name, f"git -c safe.directory='*' clone -q /src {CHECKOUT}", logs / "clone")
        assert clone.returncode == 0, clone.stdout
        yield name, logs
    finally:
        podman("rm", "--force", "--time", "5", name, timeout_s=900)  # vfs: a full copy to delete


def inside(
    name: str, script: str, log: Path, timeout_s: float = 120
) -> subprocess.CompletedProcess:
    """Run ``script`` with bash in the container, its output in ``log``."""
    proc = podman("exec", name, "bash", "-c", script, timeout_s=timeout_s)
    log.write_text(proc.stdout + proc.stderr)
    proc.stdout = "\n".join((proc.stdout + proc.stderr).splitlines()[-60:])
    return proc


def test_run_command_serves_the_page_then_test_command_passes(debian, free_port) -> None:
    name, logs = debian
    api, scene = free_port(), free_port()
    start = time.monotonic()
    podman(
        "exec",
        "--detach",
        name,
        "bash",
        "-c",
        f"cd {CHECKOUT} && bash scripts/run.sh --port {api} --viser-port {scene} "
        "> /root/run.log 2>&1",
    )
    base = f"http://127.0.0.1:{api}"
    deadline = start + 900
    while True:
        try:
            if http("GET", f"{base}/api/v1/health", timeout_s=2)[0] == 200:
                break
        except OSError:
            pass
        if time.monotonic() > deadline:
            tail = inside(name, "tail -40 /root/run.log", logs / "run-tail.log").stdout
            pytest.fail(f"run.sh: no healthy answer within 900 s:\n{tail}")
        time.sleep(2)
    run_s = time.monotonic() - start
    assert http("GET", f"{base}/")[:2] == (200, "text/html")
    assert http("GET", f"http://127.0.0.1:{scene}/", timeout_s=10)[0] == 200
    status, _, body = http("POST", f"{base}/api/v1/analysis", body=b"{}", timeout_s=120)
    assert status == 200 and b'"summary"' in body

    start = time.monotonic()
    tests = inside(
        name,
        f"cd {CHECKOUT} && EXOCRUTCH_CONTAINER_TESTS=0 bash scripts/test.sh "
        f"-p no:cacheprovider {'' if FULL else ' '.join(SMOKE)}",
        logs / "test.log",
        timeout_s=6000 if FULL else 1500,
    )
    test_s = time.monotonic() - start
    assert tests.returncode == 0, f"scripts/test.sh exited {tests.returncode}:\n{tests.stdout}"
    log = (logs / "test.log").read_text()
    summary = re.findall(r"^=*\s*(\d+ passed.*)$", log, flags=re.M)
    assert summary and "skipped" not in summary[-1], tests.stdout  # the browser test ran
    suite = "whole suite" if FULL else "smoke"
    print(f"\nbare Debian: run.sh until healthy {run_s:.0f} s, test.sh {suite} {test_s:.0f} s")
    print(summary[-1])


#: Libraries that only an optional plugin of a wheel links, with why the product never loads it.
OPTIONAL = {
    "libtbb.so.12": "numba's TBB threading layer (numba/np/ufunc/tbbpool*.so), loaded only for "
    "parallel kernels when TBB is installed; engine.stage2's kernels are serial (njit without "
    "parallel=True), so numba never picks a threading layer",
}


def test_every_shared_library_is_found(debian) -> None:
    """No system library is missing. Libraries a wheel bundles (libmujoco for MuJoCo's plugins,
    the ``*.libs`` folders of numpy and scipy) are loaded by their package at import, not from
    the system, so a name found inside the venv does not count as missing; nor does one that
    only an optional plugin links (``OPTIONAL``)."""
    name, logs = debian
    # The test lock and its Debian packages first: nothing to do after the test above passed;
    # alone, or after that test failed before its scripts/test.sh, all of them.
    script = (
        f"cd {CHECKOUT} && EXOCRUTCH_CONTAINER_TESTS=0 bash scripts/test.sh --co -q "
        "tests/test_lock.py >/dev/null && { find .venv -name '*.so*' -type f; "
        "find .venv -path '*playwright/driver/node' -type f; "
        "ls /usr/lib/chromium/chromium; } | sort -u | xargs -n1 ldd 2>/dev/null "
        "| awk '/not found/ {print \"missing\", $1}' | sort -u; "
        "find .venv -type f -name '*.so*' -printf 'bundled %f\\n'"
    )
    proc = inside(name, script, logs / "ldd.log", timeout_s=1500)
    assert proc.returncode == 0, proc.stdout
    lines = (logs / "ldd.log").read_text().splitlines()
    bundled = {w[1] for w in map(str.split, lines) if w[:1] == ["bundled"]}
    missing = (
        {w[1] for w in map(str.split, lines) if w[:1] == ["missing"]} - bundled - set(OPTIONAL)
    )
    assert not missing, f"libraries missing on a bare Debian: {sorted(missing)}"
    assert len(bundled) > 10  # the check saw the venv
