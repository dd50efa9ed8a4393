"""Benchmarks: JSON figures and PNG charts in bench/results/ (never timed unit tests)."""
