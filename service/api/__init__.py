"""The HTTP API (FastAPI): runs, sweeps, health."""
