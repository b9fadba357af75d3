"""Parameter sweeps of the closed loop (issue 11): many runs of one scenario over grids or
samples of its parameters. :mod:`unstick.sweep.outcome` runs one point on a reused plant."""
