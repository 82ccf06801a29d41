"""graspbench: a benchmark harness for grasp selection in two-step manipulation tasks."""

from __future__ import annotations

__version__ = "0.1.0"
