"""What both container tests share: podman with this folder's settings, logged commands, the
host's pip settings as build secrets, the locally made Debian 12 base image, and plain HTTP."""

import os
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
# The tag names the package set of build_base.sh: a new set needs a new tag.
BASE_IMAGE = "localhost/exocrutch-base:bookworm-git"
STARTUP_TIMEOUT_S = 180.0
# pip settings worth forwarding into the build; local paths (find-links, constraint, file://
# indexes) do not exist inside it, and the CA bundle goes in as its own secret.
PIP_KEYS = ("index-url", "extra-index-url", "trusted-host", "timeout", "retries", "proxy")


PODMAN_ENV = {
    **os.environ,
    "CONTAINERS_CONF": str(HERE / "containers.conf"),
    "CONTAINERS_STORAGE_CONF": str(HERE / "storage.conf"),
}


def podman(*args: str, timeout_s: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        ["podman", *args], env=PODMAN_ENV, capture_output=True, text=True, timeout=timeout_s
    )


def run_logged(cmd: list[str], log: Path, timeout_s: float) -> float:
    """Run ``cmd`` with its output in ``log``; return the seconds it took, fail with the tail."""
    start = time.monotonic()
    with log.open("w") as out:
        proc = subprocess.run(
            cmd, env=PODMAN_ENV, stdout=out, stderr=subprocess.STDOUT, timeout=timeout_s
        )
    took = time.monotonic() - start
    if proc.returncode != 0:
        tail = "\n".join(log.read_text(errors="replace").splitlines()[-40:])
        pytest.fail(f"{' '.join(cmd)} exited {proc.returncode} after {took:.0f} s:\n{tail}")
    return took


def host_ca_bundle() -> Path | None:
    for name in ("PIP_CERT", "REQUESTS_CA_BUNDLE", "SSL_CERT_FILE"):
        if os.environ.get(name) and Path(os.environ[name]).is_file():
            return Path(os.environ[name])
    default = Path("/etc/ssl/certs/ca-certificates.crt")
    return default if default.is_file() else None


def host_pip_conf() -> str:
    """The host's pip settings that make sense inside the build, as a pip.conf ('' if none)."""
    listed = subprocess.run(
        [sys.executable, "-m", "pip", "config", "list"], capture_output=True, text=True
    ).stdout
    settings: dict[str, str] = {}
    for line in listed.splitlines():  # e.g. global.index-url='https://…' or :env:.timeout='60'
        key, _, value = line.partition("=")
        key = key.rpartition(".")[2].removeprefix("default-")
        if key in PIP_KEYS:
            kept = [v for v in value.strip("'\"").split() if not v.startswith("file:")]
            if kept:
                settings[key] = " ".join(kept)
    if not settings:
        return ""
    return "[global]\n" + "".join(f"{k} = {v}\n" for k, v in settings.items())


def http(method: str, url: str, body: bytes | None = None, timeout_s: float = 10.0):
    """Return (status, content type, body) of one request; HTTP errors are answers too."""
    request = urllib.request.Request(url, data=body, method=method)
    if body is not None:
        request.add_header("Content-Type", "application/json")
    try:
        with urllib.request.urlopen(request, timeout=timeout_s) as response:
            return response.status, response.headers.get_content_type(), response.read()
    except urllib.error.HTTPError as error:
        return error.code, error.headers.get_content_type(), error.read()


def container_logs(name: str) -> str:
    proc = podman("logs", name)
    return "\n".join((proc.stdout + proc.stderr).splitlines()[-40:])


def build_base(log: Path) -> float:
    """Make the Debian 12 base image (kept between runs); return the seconds it took."""
    return run_logged(["bash", str(HERE / "build_base.sh"), BASE_IMAGE], log, 900)
