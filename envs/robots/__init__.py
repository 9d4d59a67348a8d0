"""Robot specs: one module per robot."""
