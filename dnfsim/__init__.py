"""dnfsim: the application layer (CLI, runs, logs, plots, batches) over nav and fdm_bridge."""

__version__ = "0.1.0"
