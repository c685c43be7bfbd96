#!/usr/bin/env bash
# Installs the Python packages of scripts/figures.py and its tests
# (scripts/figures-requirements.txt) into .venv, idempotently: pip runs only
# when .venv is new or the requirements changed since the last install.
set -euo pipefail
cd "$(dirname "$0")/.."

req=scripts/figures-requirements.txt
stamp=.venv/.figures-requirements.sha256
[ -x .venv/bin/python ] || python3 -m venv .venv
want="$(sha256sum "$req" | cut -d' ' -f1)"
if [ "$(cat "$stamp" 2>/dev/null || true)" != "$want" ]; then
  echo "rodflow figures: installing $req into .venv" >&2
  .venv/bin/python -m pip install -q --disable-pip-version-check -r "$req"
  echo "$want" > "$stamp"
fi
