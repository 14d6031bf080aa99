"""Exceptions of ``maglev_experiments.bags``. Each subclasses the builtin it refines."""

from __future__ import annotations


class BagError(Exception):
    """Base of every error raised by ``maglev_experiments.bags``."""


class BagFormatError(BagError, ValueError):
    """A bag directory, MCAP file or metadata.yaml is missing, truncated or malformed.

    ``path`` names the offending file or directory.
    """

    def __init__(self, path: object, message: str) -> None:
        self.path = str(path)
        super().__init__(f"{self.path}: {message}")


class MetadataError(BagError, ValueError):
    """An experiment-metadata field is missing or has a bad value; ``field`` names it."""

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        super().__init__(f"{field}: {message}")


class RecorderStateError(BagError, RuntimeError):
    """A writer or recorder method was called in the wrong state (not open, already closed)."""


class UnknownTypeError(BagError, KeyError):
    """A message type is not in the typestore (or no .msg file defines it)."""

    def __str__(self) -> str:  # KeyError quotes its argument; we want the sentence
        return str(self.args[0]) if self.args else ""


class LayoutError(BagError, ValueError):
    """A message type or a serialized buffer cannot be decoded with a fixed CDR layout."""


class TopicSelectionError(BagError, LookupError):
    """No topic, or more than one, carries the wanted message type; ``msgtype`` names it."""

    def __init__(self, msgtype: str, message: str) -> None:
        self.msgtype = msgtype
        super().__init__(f"{msgtype}: {message}")
