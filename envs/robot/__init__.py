"""The robot: its spec, leg IK, motions and step executors, simulation, falls, capturability."""
