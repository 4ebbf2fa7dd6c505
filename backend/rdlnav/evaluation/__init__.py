"""Evaluation: the paper's protocol, trajectory figures, Table I, and the whole reproduction."""

from rdlnav.evaluation.evaluate import (
    FIGURE,
    RESULTS,
    EvalError,
    evaluate,
    list_evaluations,
    load_evaluation,
    resolve_model,
)
from rdlnav.evaluation.executors import run_many
from rdlnav.evaluation.record import EvaluationRecord, public
from rdlnav.evaluation.run import RunSpec, run_one
from rdlnav.evaluation.stats import summarize
from rdlnav.evaluation.table import PAPER, check_claim, markdown_table, pool_runs, table_one

__all__ = [
    "FIGURE",
    "PAPER",
    "RESULTS",
    "EvalError",
    "EvaluationRecord",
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
