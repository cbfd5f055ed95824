"""Robots: the DH model and its forward kinematics, robot files, URDF conversion, the built-ins."""
