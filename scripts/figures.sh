#!/usr/bin/env bash
# Reproduces the paper's figures 2-5 with one command: installs the Python
# packages into .venv, builds rodflow, runs the two 3x3 sweeps (printed and
# dense bulk density) into out/figures/, and draws docs/figures/*.png from the
# HDF5 files. Safe to run again (sweeps are re-run with --force).
# A transient run is drawn too once `rodflow run` exists; skipped otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/venv.sh
bash scripts/setup.sh
cargo build --release --bin rodflow
rodflow=target/release/rodflow
python=.venv/bin/python
mkdir -p out/figures docs/figures

for variant in paper:printed paper-dense:dense; do
  sweep="${variant%%:*}" label="${variant##*:}"
  "$rodflow" sweep "scenarios/sweeps/$sweep.json" -o "out/figures/$sweep" --force
  "$python" scripts/figures.py steady "out/figures/$sweep/index.json" \
    --label "$label" --tag "$label" --out docs/figures
done

if "$rodflow" run --help >/dev/null 2>&1; then
  run_file=out/figures/transient-dense.h5
  if "$rodflow" run scenarios/paper-dense/alpha-0.01_nu-0.05.json -o "$run_file" --force; then
    "$python" scripts/figures.py transient "$run_file" --tag dense --out docs/figures
  else
    echo "figures.sh: the transient run failed; its figures are not redrawn" >&2
  fi
else
  echo "figures.sh: \`rodflow run\` is not available yet; skipping the transient figures" >&2
fi
