"""pushbench.envs."""
