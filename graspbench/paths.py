"""Where graspbench finds its top-level ``assets/`` and ``configs/`` folders.

In a source checkout (editable install) they sit beside the package. A wheel ships copies
inside the package as ``graspbench/_data/{assets,configs}``. ``GRASPBENCH_ROOT`` overrides both.
"""

from __future__ import annotations

import os
from pathlib import Path

from graspbench.errors import AssetError

_PKG = Path(__file__).resolve().parent


def _root_candidates() -> list[Path]:
    env = os.environ.get("GRASPBENCH_ROOT")
    out = [Path(env)] if env else []
    out += [_PKG.parent, _PKG / "_data"]
    return out


def _find(name: str) -> Path:
    for root in _root_candidates():
        path = root / name
        if path.is_dir():
            return path
    tried = ", ".join(str(r / name) for r in _root_candidates())
    raise AssetError(f"graspbench {name}/ folder not found (tried {tried}); set GRASPBENCH_ROOT")


def assets_dir() -> Path:
    """The ``assets/`` folder (robot MJCF and other model files)."""
    return _find("assets")


def configs_dir() -> Path:
    """The ``configs/`` folder (Hydra configuration groups)."""
    return _find("configs")


def lwa4_dir() -> Path:
    """The LWA4 menagerie-style model folder."""
    return assets_dir() / "lwa4_mjcf"


def iiwa14_dir() -> Path:
    """The KUKA LBR iiwa 14 R820 menagerie-style model folder."""
    return assets_dir() / "iiwa14_mjcf"
