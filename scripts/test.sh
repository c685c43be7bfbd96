#!/usr/bin/env bash
# The whole test suite, as CI runs it: set-up, formatting and lint checks, then
# every test of the workspace built with optimisation (the solvers' generic
# code is ~100x slower unoptimised).
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh
cargo fmt --all -- --check
cargo clippy --release --workspace --all-targets -- -D warnings
cargo test --release --workspace
# The Python tests (figure script, scipy peer), on the release binary.
cargo build --release --bin rodflow
bash scripts/venv.sh
.venv/bin/python -m pytest -q scripts/tests
