#!/usr/bin/env bash
# Builds rodflow's Python package (python/: PyO3, built by maturin from this
# workspace) and installs it into .venv with `pip install ./python`
# (docs/python.md), after the system libraries (scripts/setup.sh) and the
# scripts' packages (scripts/venv.sh). Runs pip only when a Rust or Python
# source of the workspace changed since the last install.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/setup.sh
bash scripts/venv.sh
stamp=.venv/.rodflow-package.sha256
want="$( (cat Cargo.toml Cargo.lock; find crates python -type f \( -name '*.rs' -o -name '*.toml' -o -name '*.py' -o -name '*.pyi' \) -not -path '*/tests/*' -not -path '*/benches/*' | LC_ALL=C sort | xargs cat) | sha256sum | cut -d' ' -f1)"
if [ "$(cat "$stamp" 2>/dev/null || true)" != "$want" ]; then
  echo "rodflow: building the rodflow Python package (python/) and installing it into .venv" >&2
  .venv/bin/python -m pip install -q --disable-pip-version-check ./python
  echo "$want" > "$stamp"
fi
