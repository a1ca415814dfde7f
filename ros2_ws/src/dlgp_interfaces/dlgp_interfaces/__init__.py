"""The stack's contracts, read by every package and depending on none of them.

- documents: :mod:`~dlgp_interfaces.problem` (``dlgp-problem/1``), :mod:`~dlgp_interfaces.plan`
  (``dlgp-plan/1``), :mod:`~dlgp_interfaces.actions` (a plan's actions),
  :mod:`~dlgp_interfaces.action_command` (``dlgp-action/1``), :mod:`~dlgp_interfaces.action_status`
  (``dlgp-action-status/1``), their JSON Schemas in ``schemas/`` and the checks of
  :mod:`~dlgp_interfaces.documents`;
- messages: :mod:`~dlgp_interfaces.block_poses` (``visualization_msgs/MarkerArray`` <-> records);
- frames: :mod:`~dlgp_interfaces.transforms` (every rotation and pose);
- what planner, simulator, perception and controller all know of the scene:
  :mod:`~dlgp_interfaces.hook`, :mod:`~dlgp_interfaces.hand`, :mod:`~dlgp_interfaces.seating`,
  :mod:`~dlgp_interfaces.markers`, :mod:`~dlgp_interfaces.camera`, :mod:`~dlgp_interfaces.marker_board`;
- what the nodes share as rclpy adapters: :mod:`~dlgp_interfaces.ros` (parameters declared from a
  table, throttled warnings, health on ``/diagnostics``, a guarded ``/clock``).

Outside :mod:`dlgp_interfaces.ros` (imported only by nodes), no module imports ROS at import time; the
message converters import the message classes when called.
"""
