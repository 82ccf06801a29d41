"""Command-line entry points (thin: configs in, typed settings to plain functions).

- ``graspbench [overrides]``: run the configured studies (both paper studies by default), append
  records to the run folder (resuming a previous run of the same study, retrying its errors), then
  write the tables, plots and report (into ``report/`` in the run folder by default; a folder holding
  other results only with ``output.overwrite_report=true``). Hydra overrides and ``--multirun`` work
  as usual; every job is checked first (:func:`precheck`), so bad input stops in one line before
  anything is created.
- ``graspbench-report RUN_DIR [--out DIR] [--stability DIR]``: rebuild tables and report from existing
  records (``records.jsonl`` or ``records.parquet``; RUN_DIR is only read), by default into
  ``RUN_DIR/report``; with ``--stability`` the executed claims are labelled robust or fragile from
  the records of a verdict-stability study.
- ``graspbench-render [--out PNG] [--object NAME]``: write a picture of the default scene
  (``scene.png`` in the working folder by default); with ``--video [--trial N] [--selection S] ...``
  an MP4 of one trial executed in physics.
- ``graspbench-view [--trial N] [--selection S] ...``: replay one executed trial in MuJoCo's viewer.
"""

from graspbench.cli.report import report_main
from graspbench.cli.study import main, precheck, run_from_config
from graspbench.cli.trial import render_main, view_main

__all__ = ["main", "precheck", "render_main", "report_main", "run_from_config", "view_main"]
