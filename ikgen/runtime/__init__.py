"""Generated solvers in Python: compile and load them, and check the poses given to them."""
