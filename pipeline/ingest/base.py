"""The shared shape of every input-format reader in ``pipeline/ingest/``.

A format module defines:

- ``FORMAT``: a short name recorded in ``ingest_log.format`` (``"sp3"``, ``"oem_kvn"`` ...);
- ``detect(head: bytes, name: str) -> bool``: True when the first bytes look like this format
  (decided from content, never from the file name alone);
- ``parse(data: bytes, source: SourceFile, options: IngestOptions) -> ParseResult``.

``parse`` either returns rows for one or more tables, or raises :class:`IngestError` with the file,
the 1-based line number and the reason (showing the expected layout where it helps). It never writes
anything: :mod:`pipeline.ingest.service` writes all-or-nothing after a successful parse.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import pyarrow as pa


class IngestError(ValueError):
    """A file was refused: ``file``, 1-based ``line`` (0 when not line-specific) and ``reason``."""

    def __init__(self, file: str, line: int, reason: str, expected: str | None = None):
        self.file, self.line, self.reason, self.expected = file, line, reason, expected
        msg = f"{file}:{line}: {reason}" if line else f"{file}: {reason}"
        if expected:
            msg += f"\n  expected: {expected}"
        super().__init__(msg)


@dataclass(frozen=True)
class SourceFile:
    name: str       # base name as given
    path: str       # path as given on the command line
    sha256: str     # of the bytes


@dataclass
class IngestOptions:
    satellite: str | None = None   # --satellite: which object of a multi-object file
    profile: str | None = None     # --profile: a declared CSV column profile
    extra: dict = field(default_factory=dict)


@dataclass
class ParseResult:
    """Rows per destination table (each conformable to its schema) plus what the log should say."""

    tables: dict[str, pa.Table]
    warnings: list[str] = field(default_factory=list)
    object_id: str | None = None
    time_start_utc: object | None = None   # numpy datetime64 or None
    time_end_utc: object | None = None
    meta: dict = field(default_factory=dict)

    @property
    def rows(self) -> int:
        return sum(t.num_rows for t in self.tables.values())
