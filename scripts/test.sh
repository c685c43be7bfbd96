#!/usr/bin/env bash
# The whole test suite, as CI runs it: set-up, formatting and lint checks, then
# every test of the workspace built with optimisation (the solvers' generic
# code is ~100x slower unoptimised).
set -euo pipefail
cd "$(dirname "$0")/.."

# Each step's wall time goes to stderr (the README quotes them).
step() {
  local start=$SECONDS
  "$@"
  echo "rodflow test: $* took $((SECONDS - start)) s" >&2
}

step bash scripts/setup.sh
step cargo fmt --all -- --check
step cargo clippy --release --workspace --all-targets -- -D warnings
step cargo test --release --workspace
# The Python tests (figure script, scipy peer, the rodflow package), on the
# release binary and the package built from this tree.
step cargo build --release --bin rodflow
step bash scripts/python-package.sh
step .venv/bin/python -m pytest -q scripts/tests python/tests
