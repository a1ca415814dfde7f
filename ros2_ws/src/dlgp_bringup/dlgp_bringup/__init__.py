"""Starting, watching and recording the stack's graph on a pip-only machine.

:mod:`~dlgp_bringup.cli` is the ``dlgp`` command (``dlgp run``, ``dlgp disturb``, ``dlgp bag``);
:mod:`~dlgp_bringup.launcher` starts the four nodes as processes and watches them, with the goal check
(:mod:`~dlgp_bringup.goal`), the disturbance schedule (:mod:`~dlgp_bringup.schedule`,
:mod:`~dlgp_bringup.disturbances`) and the run report (:mod:`~dlgp_bringup.run_report`);
:mod:`~dlgp_bringup.node_process` runs a node as a subprocess, :mod:`~dlgp_bringup.ros_graph` is an
observer node (records and publishes), :mod:`~dlgp_bringup.bag` and :mod:`~dlgp_bringup.bag_play`
write, read and replay rosbag2 MCAP bags, and :mod:`~dlgp_bringup.record` is ``dlgp-record``. The only
package of the stack it imports is the contracts package, ``dlgp_interfaces``.
"""
