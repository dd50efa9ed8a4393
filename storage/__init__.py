"""SNOFLO storage: one run = one directory with its config, results and checkpoints."""
