"""The container image builds from the Dockerfile, starts, and serves the API and the page.

Really builds and runs the image with podman (no Docker daemon, no image registry here):
the base image is Debian 12 made locally by ``build_base.sh`` (debootstrap) and kept between
runs; podman reads its settings from ``containers.conf`` and ``storage.conf`` beside this file,
so the host's own container configuration is left alone. pip inside the build gets the host's
CA bundle and index settings as build secrets, never as image layers.
"""

import json
import os
import shutil
import subprocess
import sys
import time
import urllib.error
import urllib.request
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest

pytestmark = [pytest.mark.container, pytest.mark.slow, pytest.mark.timeout(1800)]

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
BASE_IMAGE = "localhost/exocrutch-base:bookworm"
IMAGE = "localhost/exocrutch:test"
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


@pytest.fixture(scope="module")
def image(tmp_path_factory: pytest.TempPathFactory) -> str:
    if shutil.which("podman") is None:
        pytest.skip("podman is not installed (scripts/test.sh installs it)")
    logs = tmp_path_factory.mktemp("container")

    base_s = run_logged(["bash", str(HERE / "build_base.sh"), BASE_IMAGE], logs / "base.log", 900)

    build = ["podman", "build", "--format", "docker", "--network", "host", "--tag", IMAGE]
    build += ["--build-arg", f"BASE_IMAGE={BASE_IMAGE}"]
    if (ca := host_ca_bundle()) is not None:
        build += ["--secret", f"id=pip_cert,src={ca}"]
    if conf := host_pip_conf():
        (logs / "pip.conf").write_text(conf)
        build += ["--secret", f"id=pip_conf,src={logs / 'pip.conf'}"]
    build_s = run_logged([*build, str(ROOT)], logs / "build.log", 1200)
    # Drop the images that earlier builds left untagged: with vfs each one is a full copy.
    podman("image", "prune", "--force")
    print(f"\nbase image: {base_s:.0f} s, image build: {build_s:.0f} s (logs in {logs})")
    return IMAGE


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


@pytest.fixture(scope="module")
def server(image: str, free_port) -> Iterator[tuple[str, str]]:
    """The image running with its ports on free host ports; yields (container name, base URL).

    The app inside listens on the same free ports (EXOCRUTCH_PORT, EXOCRUTCH_VISER_PORT), so
    the command works the same with ``--network host`` in place of the port mappings.
    """
    api_port, viser_port = free_port(), free_port()
    name = f"exocrutch-test-{uuid.uuid4().hex[:8]}"
    run = ["run", "--detach", "--name", name]
    # No automatic health timer: podman would want systemd for it; the test runs it by hand.
    run += ["--health-interval", "disable"]
    run += ["-e", f"EXOCRUTCH_PORT={api_port}", "-e", f"EXOCRUTCH_VISER_PORT={viser_port}"]
    run += ["-p", f"127.0.0.1:{api_port}:{api_port}", "-p", f"127.0.0.1:{viser_port}:{viser_port}"]
    try:
        started = podman(*run, image)
        assert started.returncode == 0, f"podman run failed: {started.stderr}"
        base = f"http://127.0.0.1:{api_port}"
        deadline = time.monotonic() + STARTUP_TIMEOUT_S
        while True:
            if podman("inspect", "--format", "{{.State.Running}}", name).stdout.strip() != "true":
                pytest.fail(f"container stopped while starting:\n{container_logs(name)}")
            try:
                if http("GET", f"{base}/api/v1/health", timeout_s=2)[0] == 200:
                    break
            except OSError:
                pass
            if time.monotonic() > deadline:
                pytest.fail(
                    f"no healthy answer within {STARTUP_TIMEOUT_S:.0f} s:\n{container_logs(name)}"
                )
            time.sleep(1)
        yield name, base
    finally:
        podman("rm", "--force", "--time", "5", name)


def test_image_healthcheck_passes(server: tuple[str, str]) -> None:
    name, _ = server
    proc = podman("healthcheck", "run", name)
    assert proc.returncode == 0, f"HEALTHCHECK failed: {proc.stdout}{proc.stderr}"


def test_page_is_served(server: tuple[str, str]) -> None:
    name, base = server
    status, content_type, _ = http("GET", f"{base}/")
    assert (status, content_type) == (200, "text/html"), container_logs(name)


def test_analysis_of_defaults_has_summary(server: tuple[str, str]) -> None:
    name, base = server
    status, _, body = http("POST", f"{base}/api/v1/analysis", body=b"{}", timeout_s=300)
    assert status == 200, f"{status}: {body[:500]!r}\n{container_logs(name)}"
    assert "summary" in json.loads(body)
