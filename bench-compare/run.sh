#!/usr/bin/env bash
# Reproduce the Sinew vs crocoddyl comparison (see README.md):
#   1. bench-compare/.venv with crocoddyl 3.2.1, mim-solvers 0.3.0, casadi, clarabel, scipy and
#      numpy from PyPI (created once);
#   2. `cargo build --release -p sinew-cli` at the repository root (skipped with --sinew-bin);
#   3. compare.py with all arguments passed through (--quick, --with-c, --sinew-bin PATH, ...).
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(dirname "$HERE")"
VENV="$HERE/.venv"
PY="${PYTHON:-python3}"

if [ ! -x "$VENV/bin/python" ]; then
  echo "run.sh: creating $VENV" >&2
  "$PY" -m venv "$VENV"
fi
if ! "$VENV/bin/python" -c 'import crocoddyl, numpy' 2>/dev/null; then
  if ! "$VENV/bin/pip" install "crocoddyl==3.2.1" numpy; then
    echo "run.sh: crocoddyl==3.2.1 is not available, installing the latest crocoddyl" >&2
    "$VENV/bin/pip" install crocoddyl numpy
  fi
fi
# mim_solvers' and crocoddyl's C++ libraries live in the cmeel prefix of the wheels.
export LD_LIBRARY_PATH="$VENV/lib/python3.11/site-packages/cmeel.prefix/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
if ! "$VENV/bin/python" -c 'import mim_solvers, casadi, clarabel, scipy' 2>/dev/null; then
  "$VENV/bin/pip" install "mim-solvers==0.3.0" casadi clarabel scipy
fi
CROC_VERSION="$("$VENV/bin/python" -c 'import crocoddyl; print(crocoddyl.__version__)')"
echo "run.sh: crocoddyl $CROC_VERSION" >&2
if [ "$CROC_VERSION" != "3.2.1" ]; then
  echo "run.sh: warning: crocoddyl $CROC_VERSION is not 3.2.1, the version of shared/anchors" >&2
fi

build=1
for a in "$@"; do
  case "$a" in --sinew-bin|--sinew-bin=*|-h|--help) build=0 ;; esac
done

cd "$REPO"
if [ "$build" = 1 ]; then
  echo "run.sh: cargo build --release -p sinew-cli (in $REPO)" >&2
  cargo build --release -p sinew-cli
  exec "$VENV/bin/python" "$HERE/compare.py" \
    --sinew-bin "${CARGO_TARGET_DIR:-$REPO/target}/release/sinew" "$@"
fi
exec "$VENV/bin/python" "$HERE/compare.py" "$@"
