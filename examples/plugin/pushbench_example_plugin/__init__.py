"""A pushbench plugin: the robot ``kidlarge`` and the policy ``early-paper-reflex``."""
