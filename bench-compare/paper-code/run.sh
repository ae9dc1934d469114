#!/usr/bin/env bash
# Side by side on one machine: the paper's own C++ DDP code (stack-of-tasks/ddp-actuator-solver,
# its romeo_actuator problem) and Sinew on the same problem (examples/paper_code_iteration.rs):
# the time of one iteration on T = 100 knots, fastest of 400 batches of 50, wall time.
#
#   bench-compare/paper-code/run.sh PATH_TO_ddp-actuator-solver [OUT_DIR]
#
# Needs g++ and the Eigen 3 headers: EIGEN_INCLUDE (default: the copy inside the casadi wheel
# of bench-compare's venv, which bench-compare/run.sh installs).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
code="${1:?usage: run.sh PATH_TO_ddp-actuator-solver [OUT_DIR]}"
out="${2:-$root/target/paper-code}"
eigen="${EIGEN_INCLUDE:-$(ls -d "$root"/bench-compare/.venv/lib/python3*/site-packages/casadi/include/eigen3 2>/dev/null | head -1)}"
[ -f "$eigen/Eigen/Dense" ] || { echo "no Eigen headers at '$eigen': set EIGEN_INCLUDE" >&2; exit 1; }
[ -f "$code/include/ddp-actuator-solver/ddpsolver.hh" ] || { echo "$code is not a ddp-actuator-solver checkout" >&2; exit 1; }
mkdir -p "$out/include"
ln -sfn "$eigen" "$out/include/eigen3"  # the code includes <eigen3/unsupported/...>
# The code's own build type is Release; no -march, like Sinew's release profile.
g++ -O3 -DNDEBUG -w -I"$eigen" -I"$out/include" -I"$here" -I"$code/include" \
  "$here/iteration.cpp" \
  "$code/src/romeo_actuator/romeosimpleactuator.cpp" \
  "$code/src/romeo_actuator/costfunctionromeoactuator.cpp" \
  -o "$out/paper_code_iteration"
cargo build --release --example paper_code_iteration --manifest-path "$root/Cargo.toml" -q
# Alternate the two, three times each: the machine may be shared.
for run in 1 2 3; do
  echo "paper code, run $run: $("$out/paper_code_iteration")"
  "$root/target/release/examples/paper_code_iteration" --out "$out" | sed "s/^/sinew, run $run: /"
done
