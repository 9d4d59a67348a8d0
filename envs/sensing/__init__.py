"""Sensing: the IMU model, its calibration, the Kalman gain and the attitude filters."""
