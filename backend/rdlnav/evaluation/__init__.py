"""Evaluation: the paper's protocol, trajectory figures, Table I, and the whole reproduction."""

from rdlnav.evaluation.evaluate import (
    EvalError,
    evaluate,
    list_evaluations,
    load_evaluation,
    public,
    resolve_model,
)
from rdlnav.evaluation.protocol import RunSpec, run_many, run_one, summarize
from rdlnav.evaluation.table import PAPER, check_claim, markdown_table, pool_runs, table_one

__all__ = [
    "PAPER",
    "EvalError",
    "RunSpec",
    "check_claim",
    "evaluate",
    "list_evaluations",
    "load_evaluation",
    "markdown_table",
    "pool_runs",
    "public",
    "resolve_model",
    "run_many",
    "run_one",
    "summarize",
    "table_one",
]
