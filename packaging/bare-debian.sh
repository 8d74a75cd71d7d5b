#!/usr/bin/env bash
# Run packaging/smoke.sh on the built bundle inside a bare Debian 12 (debootstrap minbase: no Python, no X,
# no fonts) to which only the system packages the README lists are added. It proves that list.
#
#     sudo bash packaging/bare-debian.sh          (after packaging/build.sh; about a minute the first time)
#
# Needs root (chroot, mount), debootstrap and Debian's package mirror; the root file system is kept in
# build/bare-debian and reused. Not run by CI (it downloads 60 MB of Debian packages).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ROOTFS="${BARE_DEBIAN_ROOTFS:-$ROOT/build/bare-debian}"
SUITE="${BARE_DEBIAN_SUITE:-bookworm}"
# What the bundle needs from a bare system (README, "Offline field-office build").
PACKAGES=(libgl1 libegl1 fontconfig-config fonts-dejavu-core)

[[ -d "$ROOT/dist/planner-gui" ]] || { echo "bare-debian.sh: no dist/planner-gui (run packaging/build.sh)" >&2; exit 1; }
command -v debootstrap >/dev/null || { echo "bare-debian.sh: apt-get install debootstrap" >&2; exit 1; }

if [[ ! -x "$ROOTFS/bin/bash" ]]; then
    echo "== debootstrap --variant=minbase $SUITE $ROOTFS"
    rm -rf "$ROOTFS"
    debootstrap --variant=minbase "$SUITE" "$ROOTFS" >"$ROOT/build/bare-debian.log" 2>&1 \
        || { tail -n 20 "$ROOT/build/bare-debian.log" >&2; exit 1; }
fi
if chroot "$ROOTFS" sh -c 'command -v python3' >/dev/null 2>&1; then
    echo "bare-debian.sh: $ROOTFS has a python3; it must not" >&2
    exit 1
fi

mount -t proc proc "$ROOTFS/proc"  # the bootloader finds itself through /proc/self/exe
trap 'umount "$ROOTFS/proc"' EXIT

echo "== apt-get install ${PACKAGES[*]} (in $ROOTFS)"
chroot "$ROOTFS" env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin DEBIAN_FRONTEND=noninteractive \
    apt-get install -y -qq --no-install-recommends "${PACKAGES[@]}" >/dev/null

# The bundle, and the smoke test with the two source files whose presence makes its checks required.
rm -rf "$ROOTFS/opt/planner-gui" "$ROOTFS/opt/smoke"
cp -a "$ROOT/dist/planner-gui" "$ROOTFS/opt/planner-gui"
mkdir -p "$ROOTFS/opt/smoke/packaging"
cp "$ROOT/packaging/smoke.sh" "$ROOTFS/opt/smoke/packaging/"
for marker in planner_gui/export/excel.py planner_gui/qt/app.py; do
    if [[ -f "$ROOT/$marker" ]]; then
        mkdir -p "$ROOTFS/opt/smoke/$(dirname "$marker")" && cp "$ROOT/$marker" "$ROOTFS/opt/smoke/$marker"
    fi
done

echo "== smoke test in the bare $SUITE"
chroot "$ROOTFS" env -i PATH=/usr/bin:/bin bash /opt/smoke/packaging/smoke.sh /opt/planner-gui
