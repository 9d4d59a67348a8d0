"""A pushbench plugin: the robot ``kidsize_large`` and the policy ``early-paper-reflex``."""
