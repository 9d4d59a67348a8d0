"""pushbench.tests."""
