"""Command-line tools: ``dlgp-gen``, ``dlgp-plan``, ``dlgp-validate`` (``dlgp-bench``: in ``dlgp_bench``)."""
