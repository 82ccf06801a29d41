"""Provenance: the environment that made a study's records, stated in a manifest.

A manifest is a JSON document naming what can change a number of a record: graspbench's version and
git commit (with a dirty flag), Python, the operating system, the CPU, the BLAS numpy calls, and the
version of every installed distribution that computes something (:data:`NUMERIC_DISTRIBUTIONS`). It
also says whether the installed versions equal the lock file (``requirements/lock.txt``) when that
file sits beside the package's source (a source checkout).

Its ``manifest_id`` is a short hash of the content that can change a number (not of the time, the
number of cores, the kernel's build or the lock comparison: :data:`ID_LEFT_OUT`), so two runs in one
environment share an id and a run in another environment gets another. A run folder keeps
``manifest.json`` (the environment that last wrote records there) and ``manifests/<id>.json`` (each
earlier one); every record row names its manifest in ``manifest_id``.

This module reads the environment without importing the numeric libraries (their versions come from
the installed distributions' metadata); only numpy is imported, for its BLAS.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import json
import os
import platform
import re
import subprocess
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from graspbench import __version__
from graspbench.errors import ConfigError
from graspbench.fileio import atomic_write_text

MANIFEST_FILE = "manifest.json"
"""The manifest of the environment that last wrote records into a folder."""

MANIFESTS_DIR = "manifests"
"""Folder of the earlier manifests a folder's records name, one ``<manifest_id>.json`` each."""

MANIFEST_FORMAT = "graspbench-manifest/1"
"""The ``format`` of a manifest document."""

NUMERIC_DISTRIBUTIONS: tuple[str, ...] = (
    "mujoco",
    "mujoco-core",
    "numpy",
    "scipy",
    "ompl",
    "mink",
    "daqp",
    "qpsolvers",
    "toppra",
    "pandas",
    "pyarrow",
    "trimesh",
    "coacd",
    "hydra-core",
    "omegaconf",
)
"""Distributions whose version can change a number of a record (physics, kinematics, planning, IK,
time parameterization, mesh decomposition, tables, configs)."""

LOCK_PATH: tuple[str, ...] = ("requirements", "lock.txt")
"""Where the lock file sits, relative to the source checkout holding the package."""

ID_LENGTH = 12
"""Hex digits of a ``manifest_id``."""

_PKG = Path(__file__).resolve().parent
_SOURCE = _PKG.parent  # the checkout's top folder, in a source checkout
_GIT_TIMEOUT_S = 30.0

ID_LEFT_OUT: frozenset[tuple[str, ...]] = frozenset(
    {("format",), ("manifest_id",), ("lock",), ("cpu", "cores"), ("os", "platform")}
)
"""Facts of a manifest (paths of keys) its id leaves out, as they cannot change a number: the format,
the id itself, the lock comparison (it follows from the versions), the number of cores (a record
does not depend on the number of workers) and the full platform string (it names the kernel's build;
the system and its C library stay in)."""


def normalize_name(name: str) -> str:
    """A distribution's name in its canonical form (PEP 503: lower case, runs of ``-_.`` as ``-``)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def installed_versions() -> dict[str, str]:
    """Version of every distribution importable here, by canonical name (the first on the path wins)."""
    out: dict[str, str] = {}
    for dist in importlib.metadata.distributions():
        name = dist.metadata["Name"]
        if name:
            out.setdefault(normalize_name(name), dist.version)
    return out


def read_lock(path: Path | str) -> dict[str, str]:
    """The exact versions a lock file pins (``name==version`` lines; hashes, comments, markers skipped).

    Args:
        path: A pip requirements file of exact pins, such as ``uv pip compile`` writes.

    Returns:
        Canonical name -> pinned version.

    Raises:
        OSError: The file cannot be read.
    """
    pins: dict[str, str] = {}
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        match = re.match(r"^([A-Za-z0-9][A-Za-z0-9._-]*)(?:\[[^\]]*\])?\s*==\s*([^\s;\\]+)", line)
        if match:
            pins[normalize_name(match.group(1))] = match.group(2)
    return pins


@dataclass(frozen=True)
class LockComparison:
    """The installed versions compared with a lock file.

    Attributes:
        file: The lock file compared with; ``None`` when none was found.
        differing: ``(name, installed, locked)`` of every locked distribution installed at another
            version (``installed`` ``None``: not installed), by name.
    """

    file: Path | None
    differing: tuple[tuple[str, str | None, str], ...] = ()

    @property
    def status(self) -> str:
        """``matches``, ``differs`` or ``not found``."""
        if self.file is None:
            return "not found"
        return "differs" if self.differing else "matches"

    @property
    def summary(self) -> str:
        """One phrase: ``lock: matches``, ``lock: differs in X, Y`` or ``lock: not found``."""
        if self.status == "differs":
            return "lock: differs in " + ", ".join(name for name, _, _ in self.differing)
        return f"lock: {self.status}"

    def as_dict(self) -> dict[str, Any]:
        """The comparison as a manifest holds it."""
        return {
            "file": None if self.file is None else str(self.file),
            "status": self.status,
            "summary": self.summary,
            "differs": [{"name": n, "installed": i, "locked": v} for n, i, v in self.differing],
        }


def compare_with_lock(
    lock_file: Path | str | None, installed: Mapping[str, str] | None = None
) -> LockComparison:
    """Compares the installed versions with a lock file.

    Args:
        lock_file: The lock file; ``None`` or a missing file gives the status ``not found``.
        installed: Canonical name -> installed version; this environment's by default.

    Returns:
        The comparison: every locked distribution must be installed at its locked version
        (distributions installed beside the lock's, such as development tools, are not compared).
    """
    if lock_file is None or not Path(lock_file).is_file():
        return LockComparison(file=None)
    try:
        pins = read_lock(lock_file)
    except (OSError, UnicodeDecodeError):
        return LockComparison(file=None)
    have = installed_versions() if installed is None else {normalize_name(k): v for k, v in installed.items()}
    differing = tuple(
        (name, have.get(name), version) for name, version in sorted(pins.items()) if have.get(name) != version
    )
    return LockComparison(file=Path(lock_file), differing=differing)


def _git(*args: str) -> str:
    res = subprocess.run(
        ["git", "-C", str(_SOURCE), *args],
        capture_output=True,
        text=True,
        timeout=_GIT_TIMEOUT_S,
        check=True,
    )
    return res.stdout.strip()


def source_commit() -> dict[str, Any]:
    """The git commit of the checkout holding the package.

    Returns:
        ``commit`` (full hash) and ``dirty`` (tracked files changed since the commit), both ``None``
        when the package is not in a git checkout of its own or git is missing; ``commit_note`` says
        why then (``None`` otherwise). No path is stated, so that the manifest's id does not depend
        on where the environment lies.
    """
    try:
        top = Path(_git("rev-parse", "--show-toplevel")).resolve()
        if top != _SOURCE.resolve():
            raise LookupError("not a git checkout of graspbench (the package lies inside another repository)")
        commit = _git("rev-parse", "HEAD")
        dirty = bool(_git("status", "--porcelain", "--untracked-files=no"))
    except FileNotFoundError:
        return {"commit": None, "dirty": None, "commit_note": "git not found"}
    except subprocess.CalledProcessError:
        return {"commit": None, "dirty": None, "commit_note": "not a git checkout"}
    except subprocess.TimeoutExpired:
        return {"commit": None, "dirty": None, "commit_note": "git did not answer in time"}
    except LookupError as exc:
        return {"commit": None, "dirty": None, "commit_note": str(exc)}
    return {"commit": commit, "dirty": dirty, "commit_note": None}


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``'s ``model name``, else ``platform.processor()``)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                name, sep, value = line.partition(":")
                if sep and name.strip() == "model name" and value.strip():
                    return value.strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def blas() -> dict[str, Any] | None:
    """The BLAS numpy calls: name and version, from threadpoolctl when it is installed (the library
    loaded, with the CPU kernel it chose), else from numpy's build configuration; ``None`` when
    neither says."""
    try:
        import numpy
        from threadpoolctl import threadpool_info  # optional: not a dependency of graspbench

        for lib in threadpool_info():
            if lib.get("user_api") == "blas":
                return {
                    "name": lib.get("internal_api"),
                    "version": lib.get("version"),
                    "architecture": lib.get("architecture"),
                    "source": "threadpoolctl",
                }
    except ImportError:
        pass
    try:
        import numpy

        info = numpy.show_config(mode="dicts")["Build Dependencies"]["blas"]
    except (ImportError, AttributeError, KeyError, TypeError, ValueError):
        return None
    return {
        "name": info.get("name"),
        "version": info.get("version"),
        "build": info.get("openblas configuration"),
        "source": "numpy.show_config",
    }


def _numpy_simd() -> list[str] | None:
    """The SIMD extensions numpy found on this CPU and dispatches to."""
    try:
        import numpy

        return list(numpy.show_config(mode="dicts")["SIMD Extensions"]["found"])
    except (ImportError, AttributeError, KeyError, TypeError, ValueError):
        return None


def _id_content(doc: Mapping[str, Any], prefix: tuple[str, ...] = ()) -> dict[str, Any]:
    """A manifest without the facts of :data:`ID_LEFT_OUT`."""
    out: dict[str, Any] = {}
    for key, value in doc.items():
        path = (*prefix, str(key))
        if path not in ID_LEFT_OUT:
            out[str(key)] = _id_content(value, path) if isinstance(value, Mapping) else value
    return out


def manifest_id(manifest: Mapping[str, Any]) -> str:
    """The id of a manifest: a hash of its content that can change a number.

    Left out: the facts of :data:`ID_LEFT_OUT`.

    Args:
        manifest: A manifest (as :func:`collect_manifest` returns it, with or without its id).

    Returns:
        :data:`ID_LENGTH` hex digits of the SHA-256 of the canonical JSON of that content.
    """
    text = json.dumps(_id_content(manifest), sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return hashlib.sha256(text.encode()).hexdigest()[:ID_LENGTH]


def default_lock_file() -> Path:
    """The lock file beside the package's source (``<checkout>/requirements/lock.txt``)."""
    return _SOURCE.joinpath(*LOCK_PATH)


def collect_manifest(
    installed: Mapping[str, str] | None = None, lock_file: Path | str | None = None
) -> dict[str, Any]:
    """The manifest of this environment, read now.

    Args:
        installed: Canonical distribution name -> version; this environment's by default.
        lock_file: The lock file to compare with; :func:`default_lock_file` by default (reported
            ``not found`` when it is missing, as in an installed wheel).

    Returns:
        The manifest: ``format``, ``manifest_id``, ``graspbench`` (``version``, ``commit``, ``dirty``,
        ``commit_note``), ``python`` (``version``, ``implementation``), ``os`` (``platform``,
        ``system``, ``libc``), ``cpu`` (``model``, ``machine``, ``cores``, ``numpy_simd``), ``blas``,
        ``packages`` (each of :data:`NUMERIC_DISTRIBUTIONS`: its version, ``None`` when not
        installed) and ``lock`` (:meth:`LockComparison.as_dict`).
    """
    have = installed_versions() if installed is None else {normalize_name(k): v for k, v in installed.items()}
    manifest: dict[str, Any] = {
        "format": MANIFEST_FORMAT,
        "graspbench": {"version": __version__, **source_commit()},
        "python": {"version": platform.python_version(), "implementation": platform.python_implementation()},
        "os": {
            "platform": platform.platform(),
            "system": platform.system(),
            "libc": " ".join(platform.libc_ver()).strip() or None,
        },
        "cpu": {
            "model": cpu_model(),
            "machine": platform.machine(),
            "cores": os.cpu_count(),
            "numpy_simd": _numpy_simd(),
        },
        "blas": blas(),
        "packages": {name: have.get(name) for name in NUMERIC_DISTRIBUTIONS},
        "lock": compare_with_lock(default_lock_file() if lock_file is None else lock_file, have).as_dict(),
    }
    return {"manifest_id": manifest_id(manifest), **manifest}


@functools.cache
def _current_text() -> str:
    return json.dumps(collect_manifest())


def current_manifest() -> dict[str, Any]:
    """The manifest of this process's environment (read once per process; a fresh copy each call)."""
    return json.loads(_current_text())


def machine_facts(manifest: Mapping[str, Any]) -> dict[str, Any]:
    """The machine line of a report's Run section (cores, platform, Python, MuJoCo, NumPy), from a manifest.

    A run states it from its own manifest; ``graspbench-report --wall-time-s`` from the records'.
    """
    packages = manifest["packages"]
    return {
        "cpus": manifest["cpu"]["cores"],
        "platform": manifest["os"]["platform"],
        "python": manifest["python"]["version"],
        "mujoco": packages.get("mujoco"),
        "numpy": packages.get("numpy"),
    }


def manifest_text(manifest: Mapping[str, Any]) -> str:
    """A manifest as its file holds it (indented JSON, a final newline)."""
    return json.dumps(manifest, indent=2) + "\n"


def _read_manifest(path: Path) -> dict[str, Any] | None:
    """A manifest file's document, or ``None`` when it is not a readable manifest."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not isinstance(doc, dict) or not isinstance(doc.get("manifest_id"), str):
        return None
    return doc


def keep_manifest(folder: Path | str, manifest: Mapping[str, Any]) -> str:
    """Makes ``manifest`` the folder's ``manifest.json``, keeping an earlier other one in ``manifests/``.

    Args:
        folder: A run folder (it exists).
        manifest: The manifest of the environment about to write records there.

    Returns:
        The manifest's id.

    Raises:
        ConfigError: The folder's ``manifest.json`` is not a readable manifest (it is left as it is).
    """
    folder = Path(folder)
    path = folder / MANIFEST_FILE
    new_id = str(manifest["manifest_id"])
    text = manifest_text(manifest)
    if path.exists():
        old = _read_manifest(path)
        if old is None:
            raise ConfigError(
                f"run folder {folder} has a corrupt {MANIFEST_FILE}; it names the environment of earlier "
                "records: restore it, or use a new folder"
            )
        if old["manifest_id"] != new_id:
            earlier = folder / MANIFESTS_DIR / f"{old['manifest_id']}.json"
            if not earlier.exists():
                atomic_write_text(earlier, manifest_text(old))
        elif path.read_text(encoding="utf-8") == text:
            return new_id
    atomic_write_text(path, text)
    return new_id


def read_manifests(folder: Path | str) -> dict[str, dict[str, Any]]:
    """The manifests kept in a folder, by id: the earlier ones (``manifests/``, by id), then the latest
    (``manifest.json``). Unreadable files are left out; a folder without any gives ``{}``.

    Args:
        folder: A run folder, or a results folder a report was written into.
    """
    folder = Path(folder)
    found: dict[str, dict[str, Any]] = {}
    earlier = folder / MANIFESTS_DIR
    paths = sorted(earlier.glob("*.json")) if earlier.is_dir() else []
    for path in [*paths, folder / MANIFEST_FILE]:
        doc = _read_manifest(path) if path.is_file() else None
        if doc is not None:
            found.pop(doc["manifest_id"], None)
            found[doc["manifest_id"]] = doc
    return found


def write_manifests(folder: Path | str, manifests: Sequence[Mapping[str, Any]]) -> list[Path]:
    """Writes manifests into a folder as a run folder keeps them: the last as ``manifest.json``, the
    others as ``manifests/<id>.json``.

    Args:
        folder: The folder (created if missing).
        manifests: The manifests, the latest last.

    Returns:
        The paths written (none for no manifest).
    """
    folder = Path(folder)
    written = [
        atomic_write_text(folder / MANIFESTS_DIR / f"{m['manifest_id']}.json", manifest_text(m))
        for m in manifests[:-1]
    ]
    if manifests:
        written.append(atomic_write_text(folder / MANIFEST_FILE, manifest_text(manifests[-1])))
    return written


def describe(manifest: Mapping[str, Any]) -> dict[str, str]:
    """A manifest's facts as short texts, for a report: commit, Python, OS, CPU, BLAS, packages, lock.

    Missing facts read ``not recorded``; a missing commit reads its note.
    """
    gb = manifest.get("graspbench") or {}
    if gb.get("commit"):
        commit = str(gb["commit"])[:12] + (" (uncommitted changes)" if gb.get("dirty") else "")
    else:
        commit = f"none ({gb.get('commit_note') or 'not recorded'})"
    py = manifest.get("python") or {}
    cpu = manifest.get("cpu") or {}
    cores = f", {cpu['cores']} cores" if cpu.get("cores") else ""
    lib = manifest.get("blas") or {}
    packages = manifest.get("packages") or {}
    lock = manifest.get("lock") or {}
    return {
        "graspbench": f"{gb.get('version', 'not recorded')}, commit {commit}",
        "python": " ".join(str(x) for x in (py.get("implementation"), py.get("version")) if x)
        or "not recorded",
        "os": str((manifest.get("os") or {}).get("platform") or "not recorded"),
        "cpu": f"{cpu.get('model') or 'not recorded'}{cores}",
        "blas": " ".join(str(x) for x in (lib.get("name"), lib.get("version")) if x) or "not recorded",
        "packages": ", ".join(f"{n} {v if v is not None else '(not installed)'}" for n, v in packages.items())
        or "not recorded",
        "lock": str(lock.get("summary") or "not recorded"),
    }
