"""Jobs: training runs and evaluations in worker processes, tracked in the job table."""

from rdlnav.jobs.executor import LocalExecutor, mark_interrupted_jobs
from rdlnav.jobs.worker import worker_main

__all__ = ["LocalExecutor", "mark_interrupted_jobs", "worker_main"]
