"""SNOFLO service: the command line and the job service around the solver."""
