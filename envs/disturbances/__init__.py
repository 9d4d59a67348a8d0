"""Disturbances: the event types (pushes, collisions, sensor faults) and their manager."""
