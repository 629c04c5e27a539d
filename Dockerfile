# ExoCrutch: the API, the browser page (port 8000) and the viser 3-D scene (port 8080).
#
#   podman build --format docker -t exocrutch .      (or: docker build -t exocrutch .)
#   podman run --rm -p 8000:8000 -p 8080:8080 exocrutch
#
# BASE_IMAGE: any image with Python 3.11+ and its venv module at `python3`; the container test
# uses a Debian 12 image it makes itself with debootstrap (tests/container/build_base.sh).
# pip settings come in as optional build secrets, so nothing about them stays in the image:
#   --secret id=pip_cert,src=/etc/ssl/certs/ca-certificates.crt   CA bundle for pip (PIP_CERT)
#   --secret id=pip_conf,src=pip.conf                             a pip.conf (index URLs etc.)
# HEALTHCHECK is kept only in the Docker image format: podman needs `--format docker`.
ARG BASE_IMAGE=python:3.11-slim
FROM ${BASE_IMAGE}

# Metadata first: with podman's vfs storage each step copies the whole file system, so only the
# steps that must come after the dependency layer do (a rebuild for a code change: COPY, RUN, USER).
ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    VIRTUAL_ENV=/opt/venv \
    PATH=/opt/venv/bin:$PATH \
    EXOCRUTCH_HOST=0.0.0.0 \
    EXOCRUTCH_PORT=8000 \
    EXOCRUTCH_VISER_PORT=8080 \
    EXOCRUTCH_ALLOWED_HOSTS='["127.0.0.1", "localhost", "::1"]' \
    NUMBA_CACHE_DIR=/home/exocrutch/.cache/numba
# ALLOWED_HOSTS: the names the server answers to (Host, websocket Origin; app/server.py). The
# image is reached through a published port on the host's loopback; serving it under another
# name, set yours: -e EXOCRUTCH_ALLOWED_HOSTS='["exocrutch.example.org"]'.
# NUMBA_CACHE_DIR: the engine's compiled kernels (numba; MODEL.md N-J9 (c), N-J14), compiled once
# at build time by three analyses that run them all (the default's, the time-optimal lumbar
# actuator's and the default's under a drive too weak for it), so the first analysis of a
# container does not compile them.
EXPOSE 8000 8080
HEALTHCHECK --interval=30s --timeout=5s --start-period=60s --retries=3 \
    CMD ["python3", "-c", "import os, urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/api/v1/health' % os.environ.get('EXOCRUTCH_PORT', '8000'), timeout=4)"]
CMD ["exocrutch", "serve", "--host", "0.0.0.0"]

# Chromium prints the PDF reports (app.views.report, through Playwright); Playwright's node needs
# libatomic1. From the base image's Debian packages (the image is Debian-based).
RUN apt-get update -qq \
    && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
        chromium libatomic1 \
    && rm -rf /var/lib/apt/lists/*
# pip-secrets.sh points pip at the build secrets when they were given.
RUN printf '%s\n' \
        '[ -f /run/secrets/pip_cert ] && export PIP_CERT=/run/secrets/pip_cert' \
        '[ -f /run/secrets/pip_conf ] && export PIP_CONFIG_FILE=/run/secrets/pip_conf' \
        'true' > /usr/local/bin/pip-secrets.sh \
    && python3 -m venv "$VIRTUAL_ENV" \
    && useradd --system --create-home --home-dir /home/exocrutch --uid 10001 exocrutch
WORKDIR /home/exocrutch

# Dependencies first, in their own layer, so that a change to the code does not fetch them again:
# exactly the versions of requirements.lock (scripts/update-lock.sh refreshes it).
COPY requirements.lock /src/
RUN --mount=type=secret,id=pip_cert --mount=type=secret,id=pip_conf \
    . /usr/local/bin/pip-secrets.sh \
    && pip install -r /src/requirements.lock

COPY . /src
RUN --mount=type=secret,id=pip_cert --mount=type=secret,id=pip_conf \
    . /usr/local/bin/pip-secrets.sh \
    && pip install --no-deps /src \
    && bash -c 'source /src/scripts/lib.sh && warm_kernels python' \
    && rm -rf /src \
    && chown -R exocrutch /home/exocrutch/.cache
USER exocrutch
