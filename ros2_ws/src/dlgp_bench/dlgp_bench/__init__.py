"""Benchmarks and runners of the stack, outside the runtime packages.

- :mod:`~dlgp_bench.tables`: the paper's Tables I-III (``dlgp-bench``);
- :mod:`~dlgp_bench.sim`, :mod:`~dlgp_bench.perception`, :mod:`~dlgp_bench.control`: the benches of the
  simulator, perception and controller, and the runners they share with the tests (the controller
  closed around MuJoCo without ROS, seeded scenes, ROS test graphs);
- :mod:`~dlgp_bench.execute`: ``dlgp-execute`` (a plan carried out in MuJoCo) and its bench;
- :mod:`~dlgp_bench.report`: the marked sections of ``docs/benchmarks.md``.

This package may import every other package of the stack; none of them imports it.
"""
