"""The identity of one trial: :class:`TrialKey`.

A trial is a pure function of the study settings and its key; the key's fields are the record's
key columns (:data:`~graspbench.vocabulary.KEY_COLUMNS`), in that order.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from graspbench.vocabulary import KEY_COLUMNS

__all__ = ["TrialKey"]


@dataclass(frozen=True)
class TrialKey:
    """Identity of one trial; the trial's randomness derives from it alone.

    Attributes:
        task: Task name (:data:`~graspbench.vocabulary.TASKS`), e.g. ``"pick_place"``.
        variant: Task variant (:data:`~graspbench.vocabulary.VARIANTS`), e.g. ``"on_table"``.
        object: Manipulated object name.
        receiver: Receiving object name (pouring), ``None`` otherwise.
        trial: Trial index within the study (non-negative).
        seed: Study seed (non-negative).
    """

    task: str
    variant: str
    object: str
    receiver: str | None
    trial: int
    seed: int

    def as_dict(self) -> dict[str, Any]:
        """The key as a mapping of :data:`~graspbench.vocabulary.KEY_COLUMNS`, in that order."""
        d = asdict(self)
        return {c: d[c] for c in KEY_COLUMNS}

    def as_tuple(self) -> tuple[Any, ...]:
        """The key as the tuple :meth:`~graspbench.experiment.store.RecordStore.done_keys` holds."""
        return tuple(getattr(self, c) for c in KEY_COLUMNS)
