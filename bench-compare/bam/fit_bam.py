"""Run `bam.fit` (BAM's own CMA-ES pipeline) unchanged, with a stand-in for the optional
Weights & Biases logger it imports but only uses with --wandb."""
import runpy
import sys
import types

sys.modules.setdefault("wandb", types.ModuleType("wandb"))
sys.argv[0] = "bam.fit"
runpy.run_module("bam.fit", run_name="__main__", alter_sys=True)
