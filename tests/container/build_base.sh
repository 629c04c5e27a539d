#!/usr/bin/env bash
# Make the local Debian 12 (bookworm) base image for the container test, without any image
# registry: debootstrap a minimal root file system and import it into podman. Does nothing when
# the image already exists. Needs root, debootstrap and podman (scripts/test.sh installs them).
#
#   bash tests/container/build_base.sh [IMAGE]      default IMAGE: localhost/exocrutch-base:bookworm-git
#
# DEBIAN_MIRROR overrides debootstrap's default mirror.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
export CONTAINERS_CONF=${CONTAINERS_CONF:-$here/containers.conf}
export CONTAINERS_STORAGE_CONF=${CONTAINERS_STORAGE_CONF:-$here/storage.conf}
image=${1:-localhost/exocrutch-base:bookworm-git}

if podman image exists "$image"; then
    echo "base image $image exists"
    exit 0
fi

work=$(mktemp -d /var/tmp/exocrutch-rootfs.XXXXXX)
trap 'rm -rf "$work"' EXIT
rootfs=$work/rootfs

start=$SECONDS
# Debian bookworm's python3 is 3.11, as the project requires. This is the "bare Debian 12" of
# the README's two commands (tests/container/test_bare_debian.py): minbase plus python3-venv,
# git and ca-certificates; python3-pip only for the Dockerfile's build.
debootstrap --variant=minbase --include=python3,python3-venv,python3-pip,git,ca-certificates \
    bookworm "$rootfs" ${DEBIAN_MIRROR:+"$DEBIAN_MIRROR"}
rm -rf "$rootfs"/var/lib/apt/lists/* "$rootfs"/var/cache/apt/*.bin \
    "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/dev/*
echo "debootstrap took $((SECONDS - start)) s"

start=$SECONDS
tar --numeric-owner -C "$rootfs" -c . | podman import \
    --change 'ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin' \
    --change 'ENV LANG=C.UTF-8' \
    --change 'CMD ["/bin/bash"]' \
    - "$image"
echo "podman import took $((SECONDS - start)) s"
