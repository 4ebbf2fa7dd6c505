"""Jobs: training runs in worker processes, tracked in the job table."""

from rdlnav.jobs.executor import LocalExecutor, mark_interrupted_jobs
from rdlnav.jobs.worker import train_cfg_from_params, worker_main

__all__ = ["LocalExecutor", "mark_interrupted_jobs", "train_cfg_from_params", "worker_main"]
