"""Evaluation: the paper's protocol, trajectory figures, Table I, and the whole reproduction."""

from rdlnav.evaluation.evaluate import (
    FIGURE,
    RESULTS,
    EvalError,
    evaluate,
    figure_file,
    list_evaluations,
    load_evaluation,
    resolve_model,
)
from rdlnav.evaluation.executors import run_many
from rdlnav.evaluation.record import EvaluationRecord, public
from rdlnav.evaluation.run import RunSpec, run_one
from rdlnav.evaluation.stats import summarize
from rdlnav.evaluation.table import PAPER, check_claim, markdown_table, pool_runs, table_one
from rdlnav.evaluation.worlds import POOLED, summarize_by_world, tables_by_world

__all__ = [
    "FIGURE",
    "PAPER",
    "POOLED",
    "RESULTS",
    "EvalError",
    "EvaluationRecord",
    "RunSpec",
    "check_claim",
    "evaluate",
    "figure_file",
    "list_evaluations",
    "load_evaluation",
    "markdown_table",
    "pool_runs",
    "public",
    "resolve_model",
    "run_many",
    "run_one",
    "summarize",
    "summarize_by_world",
    "table_one",
    "tables_by_world",
]
