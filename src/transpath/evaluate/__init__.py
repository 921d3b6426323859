"""Evaluation: planners against A* on sets of tasks, one pipeline.

* :mod:`~transpath.evaluate.tasks`: the one :class:`Task` type every source yields;
* task sources: the dataset's split (:func:`~transpath.evaluate.core.run_evaluation`),
  rescaled maps (:mod:`~transpath.evaluate.ood`), MovingAI ``.scen`` files
  (:mod:`~transpath.evaluate.movingai`), the generalisation suite
  (:mod:`~transpath.evaluate.suite`) and the demo (:mod:`~transpath.evaluate.demo`);
* :mod:`~transpath.evaluate.core`: running the planners (:func:`evaluate_planners`,
  :func:`evaluate_groups`), the metrics (:class:`Evaluation`) and the report writers.

The names below are the package's public API (``from transpath.evaluate import ...``).
"""

from transpath.evaluate.core import (
    CHUNK_TASKS,
    HARDNESS_BUCKETS,
    OFFICIAL_LABELS,
    PLANNER_NAMES,
    REFERENCE,
    SUMMARY_KEYS,
    Evaluation,
    Example,
    LazyTasks,
    PlannerRecipe,
    build_planners,
    check_out_dir,
    default_planner_labels,
    environment_info,
    evaluate_groups,
    evaluate_planners,
    format_table,
    md_table,
    parse_planner_label,
    run_evaluation,
    run_meta,
    select_tasks,
    tasks_csv,
    write_report,
)
from transpath.evaluate.tasks import Task

__all__ = [
    "CHUNK_TASKS", "HARDNESS_BUCKETS", "OFFICIAL_LABELS", "PLANNER_NAMES", "REFERENCE",
    "SUMMARY_KEYS", "Evaluation", "Example", "LazyTasks", "PlannerRecipe", "Task",
    "build_planners", "check_out_dir", "default_planner_labels", "environment_info", "run_meta",
    "evaluate_groups", "evaluate_planners", "format_table", "md_table",
    "parse_planner_label", "run_evaluation", "select_tasks", "tasks_csv", "write_report",
]
