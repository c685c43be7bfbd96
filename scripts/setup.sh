#!/usr/bin/env bash
# Installs what building rodflow needs on a fresh Debian machine, idempotently:
# pkg-config and the HDF5 C library (Debian's libhdf5-dev, HDF5 1.10, with the
# high-level library libhdf5_hl whose dimension scales the files use), which
# hdf5-metno links through pkg-config, and Debian's netcdf-bin (ncdump), which
# the netCDF tests in scripts/tests run. Nothing is installed if already present.
set -euo pipefail

need_install=()
command -v pkg-config >/dev/null 2>&1 || need_install+=(pkg-config)
if ! command -v pkg-config >/dev/null 2>&1 || ! pkg-config --exists hdf5; then
  need_install+=(libhdf5-dev)
fi
command -v ncdump >/dev/null 2>&1 || need_install+=(netcdf-bin)

if [ ${#need_install[@]} -gt 0 ]; then
  echo "rodflow setup: installing ${need_install[*]}" >&2
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq "${need_install[@]}" >/dev/null
fi

command -v cargo >/dev/null 2>&1 || {
  echo "rodflow setup: cargo not found; install a Rust toolchain (rustup) first" >&2
  exit 1
}
