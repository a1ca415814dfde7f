"""Starting, watching and recording the stack's graph on a pip-only machine.

:mod:`~dlgp_bringup.node_process` runs a node as a subprocess, :mod:`~dlgp_bringup.ros_graph` is an
observer node (records and publishes), :mod:`~dlgp_bringup.bag` writes and reads rosbag2 MCAP bags and
:mod:`~dlgp_bringup.record` is ``dlgp-record``. No module imports another package of the stack.
"""
