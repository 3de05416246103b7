"""The analyses on a model: dynamics, stiffness, the screw motion, the workspace."""
