#!/usr/bin/env bash
# Compare the outputs of rodflow at BASE_REV with the working tree's, on
# every shipped scenario (scripts/compare_outputs.py):
#
#   bash scripts/compare-revisions.sh BASE_REV [compare_outputs.py options...]
#   e.g. bash scripts/compare-revisions.sh f3ed862
#        bash scripts/compare-revisions.sh main --rtol 1e-12 --verbose
#
# 1. Checks BASE_REV out into a temporary `git worktree` (detached, removed
#    at the end) and builds it with `cargo build --release --bin rodflow`
#    (no -p: the binary's package may move between revisions) into its own
#    CARGO_TARGET_DIR, $BASE_TARGET_DIR or /tmp/rodflow-compare-target, so the
#    working tree's target/ is never touched; that directory is kept, so the
#    dependencies are built once for all base revisions.
# 2. Builds the working tree as it is (uncommitted changes included) with
#    `cargo build --release --bin rodflow` into its usual target directory.
# 3. Copies both binaries to OUT/bin/rodflow-old and rodflow-new and runs
#    scripts/compare_outputs.py on them with the working tree's scenarios.
#    OUT is out/compare-<base revision> (or $COMPARE_OUT); the two binaries
#    stay there for scripts/paired_timing.py, e.g.
#      python3 scripts/paired_timing.py OUT/bin/rodflow-old OUT/bin/rodflow-new \
#          scenarios/paper/alpha-0.01_nu-0.05.json --command run
#
# Exits with compare_outputs.py's code: 0 when every output is the same (to
# the tolerance given), 1 when something differs. A cold base build (its
# dependencies included) takes many minutes on the shared 2-core machine,
# later ones reuse the kept target directory; the comparison of all shipped
# scenarios took 36 s at f3ed862 (28 scenarios x steady and run, both binaries).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD

if [ $# -lt 1 ] || [ "${1#-}" != "$1" ]; then
  echo "usage: bash scripts/compare-revisions.sh BASE_REV [compare_outputs.py options...]" >&2
  exit 2
fi
base=$1
shift
rev=$(git rev-parse --verify --quiet "$base^{commit}") || {
  echo "compare-revisions: $base is not a revision" >&2
  exit 2
}
short=$(git rev-parse --short "$rev")
base_target=${BASE_TARGET_DIR:-/tmp/rodflow-compare-target}
new_target=${CARGO_TARGET_DIR:-$root/target}
if [ "$(realpath -m "$base_target")" = "$(realpath -m "$new_target")" ]; then
  echo "compare-revisions: the base build's target directory must differ from the working tree's ($new_target)" >&2
  exit 2
fi
out=${COMPARE_OUT:-$root/out/compare-$short}

tmp=$(mktemp -d /tmp/rodflow-compare.XXXXXX)
worktree=$tmp/base
cleanup() {
  git -C "$root" worktree remove --force "$worktree" 2>/dev/null || true
  git -C "$root" worktree prune
  rm -rf "$tmp"
}
trap cleanup EXIT

echo "compare-revisions: building $short (base) in $worktree, target $base_target" >&2
git worktree add --quiet --detach "$worktree" "$rev"
(cd "$worktree" && CARGO_TARGET_DIR=$base_target cargo build --release --bin rodflow)

echo "compare-revisions: building the working tree $(git rev-parse --short HEAD)$(git diff --quiet HEAD || echo ' + changes'), target $new_target" >&2
CARGO_TARGET_DIR=$new_target cargo build --release --bin rodflow

mkdir -p "$out/bin"
cp "$base_target/release/rodflow" "$out/bin/rodflow-old"
cp "$new_target/release/rodflow" "$out/bin/rodflow-new"

bash scripts/venv.sh
echo "compare-revisions: comparing $short (old) with the working tree (new) in $out" >&2
status=0
.venv/bin/python scripts/compare_outputs.py "$out/bin/rodflow-old" "$out/bin/rodflow-new" --out "$out" "$@" || status=$?
exit "$status"
