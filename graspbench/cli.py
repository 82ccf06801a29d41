"""Command-line entry points (thin: configs in, typed settings to plain functions).

- ``graspbench [overrides]``: run the configured studies (both paper studies by default), append
  records to the run folder (resuming a previous run of the same study), then write the tables,
  plots and report. Hydra overrides and ``--multirun`` work as usual.
- ``graspbench-report RUN_DIR [--out DIR]``: rebuild tables and report from existing records.
- ``graspbench-render [--out PNG]``: write a picture of the default scene.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

from graspbench.errors import GraspbenchError


def _fail(msg: str, code: int = 2) -> None:
    print(f"graspbench: error: {msg}", file=sys.stderr)
    sys.exit(code)


def _check_writable(path: Path, what: str) -> None:
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".write_probe"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise GraspbenchError(f"{what} {path} is not writable: {exc.strerror or exc}") from exc


def _machine() -> dict[str, Any]:
    import mujoco
    import numpy

    return {
        "cpus": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
        "numpy": numpy.__version__,
    }


def run_from_config(cfg: Any) -> int:
    """Run the study a composed config describes; returns a process exit code."""

    from graspbench.config import _container, study_from_config
    from graspbench.experiment.runner import run_study
    from graspbench.experiment.store import RecordStore
    from graspbench.experiment.trial import run_trial
    from graspbench.report.tables import write_report

    try:
        study = study_from_config(cfg)
        run_dir, report_dir = Path(study.run_dir), Path(study.report_dir)
        _check_writable(run_dir, "run folder")
        _check_writable(report_dir, "report folder")
        c = _container(cfg)
        identity = {k: v for k, v in c.items() if k not in ("hydra", "output", "executor", "trials", "name")}
        store = RecordStore(run_dir, settings=identity)
        t0 = time.perf_counter()
        summary = run_study(
            list(study.keys),
            run_trial,
            study.settings,
            store,
            executor=study.executor,
            workers=study.workers,
            ray_address=study.address,
            progress=study.progress,
        )
        wall = time.perf_counter() - t0
        frame = store.frame()
        store.export()
        keys = {k.as_dict()["object"] for k in study.keys}
        frame = frame[frame["object"].isin(keys)]
        meta = {
            "command": "graspbench " + " ".join(sys.argv[1:]),
            "study": study.name,
            "trials_per_condition": int(c["trials"]),
            "trials_run_now": summary.n_run,
            "trials_resumed": summary.n_skipped,
            "errors": summary.n_errors,
            "wall_time_s": round(wall, 1),
            "machine": _machine(),
        }
        written = write_report(frame, report_dir, meta=meta)
    except GraspbenchError as exc:
        _fail(str(exc))
        return 2
    except KeyboardInterrupt:
        print("graspbench: interrupted; finished trials are kept and a rerun resumes", file=sys.stderr)
        return 130
    ok = frame.groupby("selection")["success"].mean()
    print(
        f"graspbench: {summary.n_run} trials run, {summary.n_skipped} resumed, {summary.n_errors} errors, "
        f"{wall:.1f} s; success by selection: " + ", ".join(f"{s} {ok[s]:.0%}" for s in ok.index)
    )
    print(f"graspbench: records in {run_dir}, tables and report in {report_dir} ({len(written)} files)")
    return 1 if summary.n_errors and summary.n_errors == summary.n_run and summary.n_run > 0 else 0


def _one_line(exc: BaseException) -> str:
    """A Hydra/OmegaConf composition error condensed to one line."""
    text = str(exc)
    cause = exc.__cause__ or exc.__context__
    if cause is not None and str(cause) and str(cause) not in text:
        text += "\n" + str(cause)
    lines = [ln.strip() for ln in text.splitlines()]
    keep: list[str] = []
    options: list[str] = []
    in_options = False
    for ln in lines:
        if not ln or ln.startswith(
            (
                "Config search path",
                "provider=",
                "Set the environment variable",
                "full_key:",
                "object_type=",
                "reference_type=",
            )
        ):
            in_options = False
            continue
        if ln.startswith("Available options"):
            in_options = True
            keep.append(ln.rstrip(":"))
            continue
        if in_options:
            options.append(ln)
            continue
        keep.append(ln)
    msg = "; ".join(k.rstrip(".") for k in keep) if keep else type(exc).__name__
    if options:
        msg += ": " + ", ".join(options)
    return msg


def precheck(overrides: list[str]) -> None:
    """Compose and validate the config once, before Hydra's runner, to report bad input in one line.

    Raises:
        GraspbenchError: with the condensed Hydra/OmegaConf message.
    """
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from graspbench.config import study_from_config
    from graspbench.paths import configs_dir

    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(configs_dir()), version_base="1.3"):
            cfg = compose("config", overrides=overrides)
    except GraspbenchError:
        raise
    except Exception as exc:
        raise GraspbenchError(_one_line(exc)) from exc
    finally:
        GlobalHydra.instance().clear()
    # Every value and folder is checked before Hydra creates its run folder.
    study = study_from_config(cfg)
    _check_writable(Path(study.run_dir), "run folder")
    _check_writable(Path(study.report_dir), "report folder")


def main() -> None:
    """``graspbench``: the Hydra entry point."""
    import hydra

    from graspbench.config import register_schema
    from graspbench.paths import configs_dir

    register_schema()
    args = sys.argv[1:]
    # Plain runs (no Hydra flags, no sweeps) are composed once first for one-line errors.
    if not any(a.startswith("-") for a in args) and not any(a.startswith("hydra") for a in args):
        try:
            precheck(args)
        except GraspbenchError as exc:
            _fail(str(exc))

    @hydra.main(version_base="1.3", config_path=str(configs_dir()), config_name="config")
    def _app(cfg: Any) -> None:
        code = run_from_config(cfg)
        if code:
            sys.exit(code)

    _app()


def report_main(argv: list[str] | None = None) -> None:
    """``graspbench-report RUN_DIR [--out DIR]``: tables and report from existing records."""
    from graspbench.experiment.store import RecordStore
    from graspbench.report.tables import write_report

    ap = argparse.ArgumentParser(prog="graspbench-report", description=report_main.__doc__)
    ap.add_argument("run_dir", type=Path, help="run folder holding records.jsonl")
    ap.add_argument("--out", type=Path, default=None, help="output folder (default: RUN_DIR/report)")
    args = ap.parse_args(argv)
    try:
        if not (args.run_dir / "records.jsonl").is_file():
            raise GraspbenchError(f"no records in {args.run_dir} (expected {args.run_dir / 'records.jsonl'})")
        store = RecordStore(args.run_dir, settings=None)
        out = args.out or args.run_dir / "report"
        _check_writable(out, "report folder")
        frame = store.frame()
        written = write_report(
            frame, out, meta={"command": "graspbench-report " + " ".join(argv or sys.argv[1:])}
        )
    except GraspbenchError as exc:
        _fail(str(exc))
        return
    print(f"graspbench-report: {len(frame)} records -> {out} ({len(written)} files)")


def render_main(argv: list[str] | None = None) -> None:
    """``graspbench-render``: a PNG of the default scene (MUJOCO_GL=egl works headless)."""
    from graspbench.report.render import render_default_scene

    ap = argparse.ArgumentParser(prog="graspbench-render", description=render_main.__doc__)
    ap.add_argument("--out", type=Path, default=Path("results/scene.png"))
    ap.add_argument("--object", default="master_chef_can")
    args = ap.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        path = render_default_scene(args.out, args.object)
    except GraspbenchError as exc:
        _fail(str(exc))
        return
    print(f"graspbench-render: wrote {path}")


if __name__ == "__main__":
    main()
