"""AgenticSwarm: semantic perception, mission grounding and constrained allocation for heterogeneous UAV teams."""

__version__ = "0.1.0"
