"""Benches and scripted worlds of the planner's closed loop."""
