"""``graspbench-render`` and ``graspbench-view``: one scene or one executed trial, as a picture, an
MP4 video or a replay in MuJoCo's viewer."""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path
from typing import Any

from graspbench.cli.messages import OneLineParser, check_writable, fail
from graspbench.errors import GraspbenchError


def _check_file_target(path: Path, suffix: str) -> None:
    """Refuse an output file path that cannot be written, without creating anything.

    Raises:
        GraspbenchError: ``path`` does not end in ``suffix``, is a folder, or its folder cannot be written.
    """
    if path.suffix.lower() != suffix:
        raise GraspbenchError(f"--out {path} must name a {suffix} file")
    if path.is_dir():
        raise GraspbenchError(f"--out {path} is a folder; name a {suffix} file")
    check_writable(path.absolute().parent, "folder of --out")


def _check_png_target(path: Path) -> None:
    """Refuse an output picture path that cannot be written, without creating anything.

    Raises:
        GraspbenchError: ``path`` is not a ``.png`` name, is a folder, or its folder cannot be written.
    """
    _check_file_target(path, ".png")


_TRIAL_OPTIONS = ("task", "variant", "receiver", "trial", "seed", "selection", "fps", "speed", "size")
"""Options of ``graspbench-render`` that only a video uses (``dest`` names)."""


def _add_trial_options(ap: argparse.ArgumentParser) -> None:
    """The options naming one executed trial (``graspbench-render --video``, ``graspbench-view``)."""
    ap.add_argument("--task", choices=("pick_place", "pour"), default=None, help="task (default: pick_place)")
    ap.add_argument(
        "--variant", default=None, help="task variant (default: on_table for pick_place, pour for pour)"
    )
    ap.add_argument("--receiver", default=None, help="receiver of a pour (default: red_cup)")
    ap.add_argument("--trial", type=int, default=None, help="trial index (default: 0)")
    ap.add_argument("--seed", type=int, default=None, help="study seed (default: 0)")
    ap.add_argument("--selection", default=None, help="selection whose plan is executed (default: avg)")
    ap.add_argument("--speed", type=float, default=None, help="simulated seconds per second shown (1)")


def _add_object_options(ap: argparse.ArgumentParser, default: str) -> None:
    """``--object NAME`` and ``--object-dir DIR`` (the ``object_dirs`` setting of a study)."""
    ap.add_argument("--object", default=None, help=f"object ({default})")
    ap.add_argument(
        "--object-dir",
        dest="object_dirs",
        action="append",
        type=Path,
        default=[],
        metavar="DIR",
        help="a further folder of object YAMLs, as object_dirs of a study (repeatable)",
    )


def _object_dirs(args: argparse.Namespace) -> tuple[str, ...]:
    """The ``--object-dir`` folders, absolute; a missing one is refused in one line.

    Raises:
        GraspbenchError: A folder does not exist.
    """
    for d in args.object_dirs:
        if not d.is_dir():
            raise GraspbenchError(f"--object-dir {d}: no such folder (paths are relative to {Path.cwd()})")
    return tuple(str(d.resolve()) for d in args.object_dirs)


def _trial_settings(args: argparse.Namespace) -> tuple[Any, Any]:
    """The study settings and the key of the trial the options name, checked before any work.

    Raises:
        GraspbenchError: A bad folder, an unknown name, a name defined twice, or an object that
            lacks the task's role.
    """
    from graspbench.experiment.settings import StudySettings
    from graspbench.tasks.conditions import validate_condition

    settings = StudySettings(object_dirs=_object_dirs(args))
    key = _trial_key(args)
    validate_condition(key.task, key.variant, key.object, key.receiver, settings.object_dirs)
    return settings, key


def _trial_key(args: argparse.Namespace) -> Any:
    """The TrialKey the trial options name (defaults filled in)."""
    from graspbench.experiment.key import TrialKey

    task = args.task or "pick_place"
    pour = task == "pour"
    return TrialKey(
        task=task,
        variant=args.variant or ("pour" if pour else "on_table"),
        object=args.object or ("white_cup" if pour else "master_chef_can"),
        receiver=(args.receiver or "red_cup") if pour else args.receiver,
        trial=0 if args.trial is None else args.trial,
        seed=0 if args.seed is None else args.seed,
    )


def _frame_size(text: str) -> tuple[int, int]:
    """``WIDTHxHEIGHT`` -> (width, height) [px]."""
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not m:
        raise GraspbenchError(f"--size {text!r} must be WIDTHxHEIGHT in pixels, e.g. 640x480")
    return int(m.group(1)), int(m.group(2))


def _render_video(args: argparse.Namespace, prog: str) -> str:
    """``graspbench-render --video``: check all input, record the trial, write the MP4 (and poster)."""
    import math

    from graspbench.viz.replay import record_trial
    from graspbench.viz.video import TABLE_CAMERA, check_size, render_poster, render_video

    settings, key = _trial_settings(args)
    selection = args.selection or "avg"
    out: Path = args.out or Path(f"{key.task}_{key.object}_trial{key.trial}_{selection}.mp4")
    fps = 30.0 if args.fps is None else args.fps
    speed = 1.0 if args.speed is None else args.speed
    width, height = _frame_size(args.size or "640x480")
    check_size(width, height)
    if not (math.isfinite(fps) and 0 < fps <= 120):
        raise GraspbenchError(f"--fps must be in (0, 120], got {args.fps}")
    if not (math.isfinite(speed) and 0 < speed <= 100):
        raise GraspbenchError(f"--speed must be in (0, 100], got {args.speed}")
    _check_file_target(out, ".mp4")
    if args.poster is not None:
        try:
            _check_png_target(args.poster)
        except GraspbenchError as exc:
            raise GraspbenchError(str(exc).replace("--out", "--poster")) from None
    rec = record_trial(settings, key, selection)
    camera = args.camera or TABLE_CAMERA
    video = render_video(rec, out, fps=fps, speed=speed, width=width, height=height, camera=camera)
    wrote = f"wrote {video.path} ({video.frames} frames, {video.seconds:.1f} s)"
    if args.poster is not None:
        wrote += f" and {render_poster(rec, args.poster, width, height, camera)}"
    return f"{wrote}: {rec.summary()}"


def render_main(argv: list[str] | None = None) -> None:
    """``graspbench-render``: a PNG of the default scene, or with ``--video`` an MP4 of one executed trial.

    Without ``--video`` it writes ``scene.png`` in the working folder unless ``--out`` names another
    file (the README's picture is regenerated with ``--out results/scene.png``). With ``--video`` it
    runs one trial (``--task``, ``--object``, ``--trial``, ...), executes the plan of ``--selection``
    in physics and writes an MP4 of it (``<task>_<object>_trial<N>_<selection>.mp4`` unless ``--out``
    names one), and with ``--poster FILE.png`` a poster frame. ``MUJOCO_GL=egl`` renders headless.
    Bad input, an unknown selection and a selection without a valid plan stop with one line on
    stderr and exit status 2, before anything is written.
    """
    os.environ.setdefault("MUJOCO_GL", "egl")  # before MuJoCo is first imported
    from graspbench.viz.render import DEFAULT_OBJECT, render_default_scene

    prog = "graspbench-render"
    description = (
        "A PNG of the default scene (the arm at home, an object on the table), "
        "or with --video an MP4 of one trial executed in physics."
    )
    ap = OneLineParser(prog=prog, description=description)
    ap.add_argument(
        "--out", type=Path, default=None, help="PNG file (default: scene.png), or MP4 file with --video"
    )
    _add_object_options(ap, f"{DEFAULT_OBJECT}; white_cup for a pour")
    ap.add_argument("--video", action="store_true", help="write an MP4 of one trial executed in physics")
    _add_trial_options(ap)
    ap.add_argument("--fps", type=float, default=None, help="video frames per second (default: 30)")
    ap.add_argument("--size", default=None, help="video frame size WIDTHxHEIGHT (default: 640x480)")
    ap.add_argument("--camera", default=None, help="'table' (default) or a scene camera (overview, front)")
    ap.add_argument("--poster", type=Path, default=None, help="with --video: also write a poster frame PNG")
    args = ap.parse_args(argv)
    try:
        if args.video:
            done = _render_video(args, prog)
        else:
            used = [f"--{d}" for d in (*_TRIAL_OPTIONS, "camera", "poster") if getattr(args, d) is not None]
            if used:
                verb = "needs" if len(used) == 1 else "need"
                raise GraspbenchError(
                    f"{', '.join(used)} {verb} --video (without it, a scene PNG is written)"
                )
            from graspbench.world.catalog import object_file

            out: Path = args.out or Path("scene.png")
            dirs = _object_dirs(args)
            name = args.object or DEFAULT_OBJECT
            object_file(name, dirs)  # an unknown name, or one defined twice, before anything is written
            _check_png_target(out)
            done = f"wrote {render_default_scene(out, name, dirs)}"
    except GraspbenchError as exc:
        fail(str(exc), prog=prog)
    except OSError as exc:
        fail(f"cannot write {args.out}: {exc.strerror or exc}", prog=prog)
    print(f"{prog}: {done}")


def view_main(argv: list[str] | None = None) -> None:
    """``graspbench-view``: replay one executed trial in MuJoCo's viewer.

    Takes the trial options of ``graspbench-render --video`` (``--task``, ``--object``, ``--trial``,
    ``--selection``, ...) and ``--speed``. Without a display, an unknown selection or a selection
    without a valid plan it stops with one line on stderr and exit status 2.
    """
    from graspbench.viz.view import display_problem, view_recording

    prog = "graspbench-view"
    ap = OneLineParser(prog=prog, description="Replay one trial executed in physics in MuJoCo's viewer.")
    _add_object_options(ap, "master_chef_can; white_cup for a pour")
    _add_trial_options(ap)
    args = ap.parse_args(argv)
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        settings, key = _trial_settings(args)  # names and folders first, with or without a display
        speed = 1.0 if args.speed is None else args.speed
        if not (speed > 0 and speed <= 100):
            raise GraspbenchError(f"--speed must be in (0, 100], got {args.speed}")
        if problem := display_problem():
            video = " ".join(["graspbench-render --video", *argv])
            raise GraspbenchError(f"{problem}; write a video instead: {video}")
        from graspbench.viz.replay import record_trial

        rec = record_trial(settings, key, args.selection or "avg")
        print(f"{prog}: {rec.summary()}", flush=True)
        view_recording(rec, speed, say=lambda message: print(f"{prog}: {message}", flush=True))
    except GraspbenchError as exc:
        fail(str(exc), prog=prog)
    except KeyboardInterrupt:  # Ctrl+C in the terminal closes the viewer
        sys.exit(130)
