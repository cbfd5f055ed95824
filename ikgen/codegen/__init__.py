"""Code generation: lower a plan to straight-line IR, render the IR in each backend's templates."""
