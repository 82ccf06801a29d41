"""How the report prints and orders the names found in records.

Display names are the paper's spellings ("Master Chef", "Red cup", "Avg"); the order of objects and
receivers is the row order of the paper's tables, so that every table, summary and plot lists
groups the same way. Names the paper does not know sort after these, by name.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from graspbench.vocabulary import ALL_VARIANTS, SELECTION_ORDER, TASKS, is_builtin_selection

PICK_PLACE_OBJECTS: tuple[str, ...] = (
    "master_chef_can",
    "green_plushie",
    "pringles",
    "soft_scrub",
    "sun_maid",
    "yellow_cone",
)
"""Objects of the paper's pick-and-place tables (I, II), in its row order."""

POURED_OBJECTS: tuple[str, ...] = ("pringles", "white_cup", "soft_scrub")
"""Objects poured in the paper's tables III, IV and V, in its row order."""

RECEIVERS: tuple[str, ...] = ("red_cup", "red_plate", "red_bowl")
"""Receivers of the paper's pouring tables, in its table order (III, IV, V)."""

OBJECT_ORDER: tuple[str, ...] = PICK_PLACE_OBJECTS + tuple(
    o for o in POURED_OBJECTS if o not in PICK_PLACE_OBJECTS
)
"""Every object the paper names, pick-and-place objects first."""

DISPLAY_NAMES: dict[str, str] = {
    "master_chef_can": "Master Chef",
    "green_plushie": "Green plushie",
    "pringles": "Pringles",
    "soft_scrub": "Soft Scrub",
    "sun_maid": "Sun maid",
    "yellow_cone": "Yellow cone",
    "white_cup": "White cup",
    "red_cup": "Red cup",
    "red_plate": "Red plate",
    "red_bowl": "Red bowl",
    "start": "Start",
    "goal": "Goal",
    "avg": "Avg",
    "worst": "Worst",
    "random": "Random",
}
"""The paper's spelling of objects, receivers and selections."""

DASH = "\u2013"
"""En dash (U+2013) between the ends of a printed range, as in a Wilson interval."""


def display_name(name: str) -> str:
    """Human-readable name of an object, receiver or selection as the paper prints it.

    Args:
        name: A name as records store it (``master_chef_can``).

    Returns:
        The paper's spelling, or the name with spaces and a capital for names the paper lacks; a
        selection rule's dotted path (``mypkg.rules:my_rule``) as it is.
    """
    if ":" in name:
        return name
    return DISPLAY_NAMES.get(name, name.replace("_", " ").capitalize())


def _present(values: Sequence[str] | set[str]) -> set[str]:
    """The distinct names of ``values``, missing ones (not strings: an error row's selection) left out."""
    return {v for v in values if isinstance(v, str)}


def user_selections(values: Sequence[str] | set[str]) -> list[str]:
    """The distinct selections of ``values`` that are not built in (users' rules), by name; missing
    values (an error row's selection) are left out."""
    return sorted({v for v in _present(values) if not is_builtin_selection(v)})


def rank(value: str, order: Sequence[str]) -> tuple[int, str]:
    """Sort key of ``value`` in ``order``: its position, or after every listed name, by name."""
    return (order.index(value), "") if value in order else (len(order), value)


def ordered(values: Sequence[str] | set[str], order: Sequence[str]) -> list[str]:
    """The distinct ``values`` in ``order`` first, then the others by name.

    Missing values (not strings: the selection of a trial's error row is missing) are left out.
    """
    return sorted(_present(values), key=lambda v: rank(v, order))


def group_sort_key(key: Sequence[str]) -> tuple[Any, ...]:
    """Sort key of a (task, variant, object, receiver[, selection]) tuple: the paper's order, then by name.

    Args:
        key: Four or five names; a fifth is the selection.

    Returns:
        A tuple comparing task, variant, receiver, object (and selection) in that order.
    """
    task, variant, obj, receiver = key[:4]
    out: tuple[Any, ...] = (
        rank(task, TASKS),
        rank(variant, ALL_VARIANTS),
        rank(receiver, RECEIVERS),
        rank(obj, OBJECT_ORDER),
    )
    if len(key) > 4:
        out += (rank(key[4], SELECTION_ORDER),)
    return out
