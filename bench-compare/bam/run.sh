#!/usr/bin/env bash
# BAM (better-actuator-models, Rhoban) fitted on the same training logs as Sinew's diagnose and
# scored on the same held-out logs with its own metric. Usage: bench-compare/bam/run.sh [TRIALS]
# [MODELS] (default 3000 trials, the count of BAM's published comparison; models "m1 m6").
# Needs Python 3.12.
set -euo pipefail
cd "$(dirname "$0")"
HERE=$(pwd)
TRIALS=${1:-3000}
MODELS=${2:-m1 m6}
VENV=$(realpath -m "${BAM_VENV:-.venv}")
if [ ! -x "$VENV/bin/python" ]; then
  "$(pyenv root)"/versions/3.12.1/bin/python -m venv "$VENV"
  "$VENV/bin/pip" install -q better-actuator-models optuna==4.3.0 cmaes
fi
DATA=../../identify/data/xl330
WORK=${BAM_WORK:-work}
rm -rf "$WORK" && mkdir -p "$WORK"/{raw_train,raw_test,train,test}
"$VENV/bin/python" to_bam_json.py "$WORK/raw_train" \
  $DATA/xl330_kp100_{sin_sin,lift_and_drop,up_and_down}.csv $DATA/xl330_kp800_{lift_and_drop,sin_time_square,up_and_down}.csv
"$VENV/bin/python" to_bam_json.py "$WORK/raw_test" $DATA/xl330_kp100_sin_time_square.csv $DATA/xl330_kp800_sin_sin.csv
for s in train test; do
  "$VENV/bin/python" -m bam.process --raw "$WORK/raw_$s" --logdir "$WORK/$s" --dt 0.005 > /dev/null
done
# The models fit at the same time (one process each).
fit() {
  local m=$1 start end
  start=$(date +%s.%N)
  (cd "$WORK" && "$VENV"/bin/python "$HERE/fit_bam.py" --logdir train --actuator xl330 --model "$m" \
      --method cmaes --trials "$TRIALS" --output "params_$m.json" > "fit_$m.log" 2>&1)
  end=$(date +%s.%N)
  echo "{\"model\": \"$m\", \"trials\": $TRIALS, \"fit_seconds\": $(echo "$end - $start" | bc)}" > "$WORK/time_$m.json"
  "$VENV/bin/python" score.py "$WORK/params_$m.json" "$WORK/test" > "$WORK/heldout_$m.json"
  "$VENV/bin/python" score.py "$WORK/params_$m.json" "$WORK/train" > "$WORK/train_$m.json"
}
for m in $MODELS; do fit "$m" & done
wait
for m in $MODELS; do cat "$WORK/time_$m.json" "$WORK/heldout_$m.json"; done
