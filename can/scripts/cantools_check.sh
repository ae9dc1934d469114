#!/usr/bin/env bash
# Decodes a recorded candump log with cantools (from PyPI, into a venv under the cargo target
# directory) and the shipped DBC file, and checks the values against what was sent.
set -euo pipefail
cd "$(dirname "$0")/../.."
target="${CARGO_TARGET_DIR:-target}"
venv="$target/cantools-venv"
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import cantools" 2>/dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check "cantools==45.1.0"
fi
out="$target/candump-check"
cargo run --quiet -p sinew-can --example record_candump -- "$out"
"$venv/bin/python" can/scripts/check_candump.py can/sinew.dbc "$out/traffic.log" "$out/expected.jsonl"
