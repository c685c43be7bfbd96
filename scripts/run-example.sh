#!/usr/bin/env bash
# Runs a paper scenario end to end: set-up, build, the steady solve of the
# paper case (alpha_bar = 0.01, nu_bar = 0.05) written to out/, and a read-back
# of the HDF5 file with h5py (installed into .venv by scripts/venv.sh).
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh
cargo build --release --bin rodflow
mkdir -p out
scenario=scenarios/paper/alpha-0.01_nu-0.05.json
out=out/alpha-0.01_nu-0.05.h5
./target/release/rodflow check "$scenario"
./target/release/rodflow steady "$scenario" -o "$out" --force

bash scripts/venv.sh
.venv/bin/python scripts/show.py "$out"
