"""Scenario batches: batch files, seeded scenario generation, execution on local cores or a
Dask cluster, and the batch report."""

from dnfsim.batch.run import WORKER_PID, BatchSummary, run_batch

__all__ = ["WORKER_PID", "BatchSummary", "run_batch"]
