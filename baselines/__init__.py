"""pushbench.baselines."""
