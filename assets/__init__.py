"""pushbench.assets."""
