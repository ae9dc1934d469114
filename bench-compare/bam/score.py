"""Score a BAM params file on BAM-processed logs with BAM's own metric (closed-loop rollout
from the first sample, MAE of the position), one line of JSON per log and the mean."""
import glob
import json
import sys

import numpy as np
from bam import simulate
from bam.model import load_model

model = load_model(sys.argv[1])
scores = []
for path in sorted(glob.glob(f"{sys.argv[2]}/*.json")):
    log = json.load(open(path))
    result = simulate.Simulator(model).rollout_log(log, reset_period=None, simulate_control=True)
    positions = np.array(result[0])
    measured = np.array([e["position"] for e in log["entries"]])
    scores.append({"file": path.split("/")[-1], "mae_rad": float(np.mean(np.abs(positions - measured)))})
print(json.dumps({"logs": scores, "mean_mae_rad": float(np.mean([s["mae_rad"] for s in scores]))}))
