"""One-line messages of the command-line entry points: errors, warnings, usage errors and the
writability check every entry point makes before it creates anything."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import NoReturn

PROG = "graspbench"
"""The study command's name, the default in its messages."""


def say_error(msg: str, prog: str = PROG) -> None:
    """Print ``<prog>: error: <msg>`` as one line on stderr."""
    print(f"{prog}: error: {' '.join(str(msg).split())}", file=sys.stderr)


def say_warning(msg: str, prog: str = PROG) -> None:
    """Print ``<prog>: warning: <msg>`` as one line on stderr."""
    print(f"{prog}: warning: {' '.join(str(msg).split())}", file=sys.stderr)


def fail(msg: str, code: int = 2, prog: str = PROG) -> NoReturn:
    """Print ``<prog>: error: <msg>`` as one line on stderr and exit with ``code``."""
    say_error(msg, prog)
    sys.exit(code)


def check_writable(path: Path, what: str) -> None:
    """Check that ``path`` is a writable folder or could be created as one (see
    :func:`graspbench.experiment.folders.check_writable`: it really tries, leaving nothing behind).

    Raises:
        GraspbenchError: Naming the folder and why it cannot be written.
    """
    from graspbench.experiment.folders import check_writable

    check_writable(path, what)


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line, ``<prog>: error: <message>``, exit 2."""

    def error(self, message: str) -> NoReturn:
        fail(f"{message} (see {self.prog} --help)", prog=self.prog)
