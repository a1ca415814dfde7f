"""D-LGP planner: target-centric logic-geometric programming for tabletop rearrangement."""
