"""Message accounting: what the recorder received, against the publishers' sequence numbers and
what the bag holds. "Nothing is lost" is checked, not assumed."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any


@dataclass
class TopicAccount:
    """Counters of one topic.

    Attributes
    ----------
    received : int
        Messages handed to the recorder.
    written : int
        Messages written to the bag.
    first_sequence, last_sequence : int or None
        Publisher sequence numbers seen first and highest (``None`` when unknown).
    missing : int
        Sequence numbers skipped (gaps): messages the publisher sent that never arrived.
    out_of_order : int
        Messages whose sequence number was not above the highest seen (duplicates or reordering).
    """

    received: int = 0
    written: int = 0
    first_sequence: int | None = None
    last_sequence: int | None = None
    missing: int = 0
    out_of_order: int = 0

    def note(self, sequence: int | None) -> None:
        """Count one received message with publisher ``sequence`` (``None`` when not known)."""
        self.received += 1
        if sequence is None:
            return
        seq = int(sequence)
        if self.last_sequence is None:
            self.first_sequence = self.last_sequence = seq
        elif seq > self.last_sequence:
            self.missing += seq - self.last_sequence - 1
            self.last_sequence = seq
        else:
            self.out_of_order += 1

    @property
    def published(self) -> int | None:
        """Messages the publisher sent from the first seen to the last seen (``None`` when unknown)."""
        if self.first_sequence is None or self.last_sequence is None:
            return None
        return self.last_sequence - self.first_sequence + 1

    @property
    def lost(self) -> int:
        """Messages lost on the way to the bag: skipped sequence numbers plus received-but-unwritten."""
        return self.missing + (self.received - self.written)


def accounting_to_json(accounts: Mapping[str, TopicAccount]) -> str:
    """JSON of the accounting (custom data ``maglev.accounting``)."""
    return json.dumps(
        {topic: {**asdict(a), "published": a.published, "lost": a.lost} for topic, a in accounts.items()},
        sort_keys=True,
    )


def accounting_from_json(data: Mapping[str, Any]) -> dict[str, TopicAccount]:
    """Inverse of :func:`accounting_to_json` (derived fields are recomputed, not read)."""
    fields = TopicAccount.__dataclass_fields__
    return {t: TopicAccount(**{k: v for k, v in d.items() if k in fields}) for t, d in data.items()}


@dataclass(frozen=True)
class CountCheck:
    """Bag message counts against the recorder's accounting.

    ``mismatched`` maps topic -> (accounted written, counted in the bag); empty when they agree.
    ``lost`` is the accounting's total of lost messages. ``complete`` means both are clean.
    """

    mismatched: dict[str, tuple[int, int]]
    lost: int

    @property
    def complete(self) -> bool:
        """True when the bag holds what was written and nothing was lost."""
        return not self.mismatched and self.lost == 0


def check_counts(accounts: Mapping[str, TopicAccount], bag_counts: Mapping[str, int]) -> CountCheck:
    """Compare accounted ``written`` counts with the bag's per-topic message counts."""
    mismatched = {
        t: (a.written, int(bag_counts.get(t, 0)))
        for t, a in accounts.items()
        if a.written != bag_counts.get(t, 0)
    }
    for t, n in bag_counts.items():
        if t not in accounts and n:
            mismatched[t] = (0, int(n))
    return CountCheck(mismatched, sum(a.lost for a in accounts.values()))
