"""What the stack's nodes share as rclpy adapters; only nodes (and their tests) import this subpackage.

- :mod:`~dlgp_interfaces.ros.parameters`: node parameters declared from a table, with descriptors
  (description and units, type, range, read-only), typed getters, "not given" told apart from every
  value, and a clean exit at start-up on a bad value;
- :mod:`~dlgp_interfaces.ros.throttled_log`: warnings about rejected input, at most one a second per topic.
- :mod:`~dlgp_interfaces.ros.diagnostics`: health records (rates over a window, rejections by reason,
  OK/WARN/ERROR levels), the ``diagnostic_msgs/DiagnosticArray`` each node publishes on ``/diagnostics``,
  and :class:`~dlgp_interfaces.ros.diagnostics.RejectionLog` (a rejected message cut, counted, logged);
- :mod:`~dlgp_interfaces.ros.sim_clock`: ``/clock`` messages that are no time refused before rclpy's time
  source raises on them;
- :mod:`~dlgp_interfaces.ros.shutdown`: an exception out of a node's spin told apart from SIGINT's
  shutdown racing it.

:mod:`~dlgp_interfaces.ros.parameters`, :mod:`~dlgp_interfaces.ros.sim_clock` and
:mod:`~dlgp_interfaces.ros.shutdown` import rclpy at module level; the rest of :mod:`dlgp_interfaces`
does not.
"""
