#!/usr/bin/env bash
# LinuxCNC's standalone RS274NGC interpreter, without the 114 packages of a full install:
# Debian's linuxcnc-uspace unpacked into /opt/pmwm-linuxcnc, plus the one library it needs.
# pmwm_pin finds rs274 there (or on PATH, or at $PMWM_RS274). Run as root.
set -euo pipefail
root=${1:-/opt/pmwm-linuxcnc}
if [ -x "$root/usr/bin/rs274" ]; then exit 0; fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
(cd "$work" && apt-get download -qq linuxcnc-uspace 2>/dev/null) \
  || (apt-get update -qq && cd "$work" && apt-get download -qq linuxcnc-uspace 2>/dev/null)
mkdir -p "$root"
dpkg -x "$work"/linuxcnc-uspace_*.deb "$root"
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libboost-python1.74.0 >/dev/null
