#!/usr/bin/env bash
# Decodes MIT-protocol frames with cantools (from PyPI, into a venv under the cargo target
# directory) and the shipped can/mit_ak80-9.dbc, and checks the values against Sinew's decoder.
set -euo pipefail
cd "$(dirname "$0")/../.."
target="${CARGO_TARGET_DIR:-target}"
venv="$target/cantools-venv"
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import cantools" 2>/dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check "cantools==45.1.0"
fi
mkdir -p "$target/mit-check"
cargo run --quiet -p sinew-can --example record_mit_frames -- "$target/mit-check/frames.jsonl"
"$venv/bin/python" can/scripts/check_mit_dbc.py can/mit_ak80-9.dbc "$target/mit-check/frames.jsonl"
