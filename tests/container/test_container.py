"""The container image builds from the Dockerfile, starts, and serves the API and the page.

Really builds and runs the image with podman (no Docker daemon, no image registry here):
the base image is Debian 12 made locally by ``build_base.sh`` (debootstrap) and kept between
runs; podman reads its settings from ``containers.conf`` and ``storage.conf`` beside this file,
so the host's own container configuration is left alone. pip inside the build gets the host's
CA bundle and index settings as build secrets, never as image layers.
"""

import json
import shutil
import time
import uuid
from collections.abc import Iterator

import pytest
from container_helpers import (
    BASE_IMAGE,
    ROOT,
    STARTUP_TIMEOUT_S,
    build_base,
    container_logs,
    host_ca_bundle,
    host_pip_conf,
    http,
    podman,
    run_logged,
)

pytestmark = [pytest.mark.container, pytest.mark.slow, pytest.mark.timeout(1800)]

IMAGE = "localhost/exocrutch:test"


@pytest.fixture(scope="module")
def image(tmp_path_factory: pytest.TempPathFactory) -> str:
    if shutil.which("podman") is None:
        pytest.skip("podman is not installed (scripts/test.sh installs it)")
    logs = tmp_path_factory.mktemp("container")

    base_s = build_base(logs / "base.log")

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
        podman("rm", "--force", "--time", "5", name, timeout_s=900)  # vfs: a full copy to delete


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


def test_pdf_report_is_printed_in_the_image(server: tuple[str, str]) -> None:
    """Chromium is a runtime dependency of the image (PDF reports)."""
    name, base = server
    status, content_type, body = http(
        "POST", f"{base}/api/v1/report?format=pdf", body=b"{}", timeout_s=300
    )
    assert status == 200, f"{status}: {body[:300]!r}\n{container_logs(name)}"
    assert (content_type, body[:5]) == ("application/pdf", b"%PDF-")
