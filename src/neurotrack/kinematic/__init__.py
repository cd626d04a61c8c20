"""Kinematic (outer-loop) tracking laws."""
