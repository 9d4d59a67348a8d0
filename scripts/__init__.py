"""pushbench.scripts."""
