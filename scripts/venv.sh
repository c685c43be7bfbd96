#!/usr/bin/env bash
# Installs the Python packages of rodflow's scripts into .venv, idempotently:
# scripts/requirements.txt, which includes the figure script's and the scipy
# peer's own requirement files. pip runs only when .venv is new or one of the
# requirement files changed since the last install. rodflow's own Python
# package is scripts/python-package.sh.
set -euo pipefail
cd "$(dirname "$0")/.."

files=(scripts/requirements.txt scripts/figures-requirements.txt scripts/peer/requirements.txt)
stamp=.venv/.requirements.sha256
[ -x .venv/bin/python ] || python3 -m venv .venv
want="$(cat "${files[@]}" | sha256sum | cut -d' ' -f1)"
if [ "$(cat "$stamp" 2>/dev/null || true)" != "$want" ]; then
  echo "rodflow: installing the Python packages of scripts/ into .venv" >&2
  .venv/bin/python -m pip install -q --disable-pip-version-check -r scripts/requirements.txt
  echo "$want" > "$stamp"
fi

