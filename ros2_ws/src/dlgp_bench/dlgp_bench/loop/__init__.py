"""The closed-loop benchmark ``dlgp-loop-bench``: whole-stack episodes (``dlgp run``) per problem row,
seed and disturbance condition (docs/closed-loop-bench.md)."""
