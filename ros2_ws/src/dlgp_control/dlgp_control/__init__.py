"""Operational-space control of the Panda on Pinocchio, tracking object-centric targets."""
