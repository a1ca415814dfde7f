"""Hostile input and killed nodes: the fault bench of the ROS graph (``dlgp-fault-bench``)."""
