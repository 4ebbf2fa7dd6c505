"""Jobs: training runs, evaluations and collections with the expert, in worker processes,
tracked in the job table."""

from rdlnav.jobs.collect import CollectCfg
from rdlnav.jobs.executor import LocalExecutor, mark_interrupted_jobs
from rdlnav.jobs.worker import worker_main

__all__ = ["CollectCfg", "LocalExecutor", "mark_interrupted_jobs", "worker_main"]
