"""Motion planning: S-curve speed laws, Cartesian paths, following and tracking them with IK."""
