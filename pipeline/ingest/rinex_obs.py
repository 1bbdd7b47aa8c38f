"""RINEX / Compact RINEX (Hatanaka) observation files: recognised, and refused on purpose.

A receiver observation file (``OBSERVATION DATA`` in the ``RINEX VERSION / TYPE`` header line, or the
``COMPACT RINEX FORMAT`` first line) holds pseudoranges and carrier phases, not an ephemeris; turning it
into an orbit is precise orbit determination, outside ingest. Refusing it with that reason (rather than
"unknown format") is the deliberate behaviour for ``leo_gps_pod/GRCB2080.10D``.
"""
from __future__ import annotations

from pipeline.ingest.base import IngestError, IngestOptions, ParseResult, SourceFile

FORMAT = "rinex_obs"


def detect(head: bytes, name: str) -> bool:
    first = head.split(b"\n", 1)[0]
    return b"CRINEX VERS" in first or (b"RINEX VERSION / TYPE" in first and b"OBSERVATION" in first)


def parse(data: bytes, source: SourceFile, options: IngestOptions) -> ParseResult:
    kind = "Compact RINEX (Hatanaka) " if data.startswith(b"1.0") or b"CRINEX" in data[:80] else "RINEX "
    raise IngestError(source.name, 1, f"{kind}GPS receiver observations, not an ephemeris; not ingested "
                      "(orbit determination from raw observations is outside ingest)")
