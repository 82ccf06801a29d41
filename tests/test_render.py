"""Tests of graspbench.viz.render and the input contract of ``graspbench-render``.

Rendering runs in a subprocess with ``MUJOCO_GL=egl``: MuJoCo picks its OpenGL backend when first
imported, which in this process happened before this module (in ``conftest.py``).
"""

from __future__ import annotations

import hashlib
import os
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib import image as mpl_image

from graspbench.cli import render_main
from graspbench.viz.render import grid, save_png

REPO = Path(__file__).resolve().parents[1]
COMMITTED_SCENE = REPO / "results" / "scene.png"


def _render(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MUJOCO_GL": "egl"}
    code = "import sys; from graspbench.cli import render_main; render_main(sys.argv[1:])"
    return subprocess.run(
        [sys.executable, "-c", code, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300
    )


def _fails(argv: list[str], needle: str, capsys: pytest.CaptureFixture[str]) -> str:
    with pytest.raises(SystemExit) as exit_:
        render_main(argv)
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("graspbench-render: error: "), err
    assert needle in lines[0], lines[0]
    return lines[0]


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


# ----------------------------------------------------------------------------------------- pictures
def test_grid_tiles_row_by_row_on_white() -> None:
    a, b, c = (np.full((2, 3, 3), v, dtype=np.uint8) for v in (10, 20, 30))
    out = grid([a, b, c], cols=2)
    assert out.shape == (4, 6, 3)
    assert (out[:2, :3] == 10).all() and (out[:2, 3:] == 20).all() and (out[2:, :3] == 30).all()
    assert (out[2:, 3:] == 255).all()


def test_save_png_round_trip(tmp_path: Path) -> None:
    img = np.zeros((4, 5, 3), dtype=np.uint8)
    img[1, 2] = (255, 0, 128)
    path = save_png(img, tmp_path / "sub" / "x.png")
    back = mpl_image.imread(path)
    assert back.shape[:2] == (4, 5)
    assert np.allclose(back[1, 2, :3], np.array([255, 0, 128]) / 255.0, atol=1 / 255)
    assert sorted(p.name for p in path.parent.iterdir()) == ["x.png"]  # no temporary file left


def test_default_output_is_in_the_working_folder(tmp_path: Path) -> None:
    before = _digest(COMMITTED_SCENE)
    proc = _render(cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    data = (tmp_path / "scene.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", data[16:24])  # the IHDR chunk comes first
    assert (width, height) == (1280, 480)  # two 640 x 480 views side by side
    assert _digest(COMMITTED_SCENE) == before


_TRIAL = """
import sys
from pathlib import Path

from graspbench.experiment import StudySettings, TrialKey
from graspbench.viz import render_trial

key = TrialKey("pick_place", "on_table", "master_chef_can", None, 0, 0)
render_trial(StudySettings(), key, Path(sys.argv[1]))
"""


def test_render_trial_shows_grasp_and_goal_per_selection(tmp_path: Path) -> None:
    out = tmp_path / "trial.png"
    env = {**os.environ, "MUJOCO_GL": "egl"}
    proc = subprocess.run(
        [sys.executable, "-c", _TRIAL, str(out)], env=env, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    width, height = struct.unpack(">II", out.read_bytes()[16:24])
    assert (width, height) == (1280, 960)  # rows avg and worst, columns grasp and goal


# ----------------------------------------------------------------------------------------- bad input
def test_unwritable_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    _fails(["--out", str(blocker / "sub" / "scene.png")], "a_file is not a folder", capsys)
    assert blocker.read_text() == "not a folder"


def test_read_only_output_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = tmp_path / "ro"
    folder.mkdir()
    real_access = os.access

    def access(path: object, mode: int, **kw: object) -> bool:  # a read-only folder, even for root
        if Path(str(path)) == folder and mode & os.W_OK:
            return False
        return real_access(path, mode, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(os, "access", access)
    _fails(["--out", str(folder / "scene.png")], "not writable", capsys)
    assert list(folder.iterdir()) == []


def test_output_must_be_a_png_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _fails(["--out", str(tmp_path)], "must name a .png file", capsys)
    (tmp_path / "pic.png").mkdir()
    _fails(["--out", str(tmp_path / "pic.png")], "is a folder", capsys)


def test_unknown_object_names_the_valid_ones(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "new" / "scene.png"
    line = _fails(["--object", "teapot", "--out", str(out)], "teapot", capsys)
    assert "master_chef_can" in line and "pringles" in line
    assert not (tmp_path / "new").exists()


def test_usage_error_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    _fails(["--colour", "red"], "unrecognized arguments", capsys)
