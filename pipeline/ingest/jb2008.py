"""JB2008 solar and geomagnetic index files from Space Environment Technologies: ``SOLFSMY`` (daily F10,
S10, M10, Y10 and their 81-day centred values) and ``DTCFILE`` (hourly Dst-derived temperature change dTc).

Decision: **refused deliberately**. rgtops' density models are NRLMSISE-00, Harris-Priester and the TMLA
exponential model; none takes S10/M10/Y10 or dTc, and storing indices no model reads would only invite a
silent mismatch. The file is recognised (so the refusal names the real reason instead of "unknown format")
and :func:`parse` raises :class:`IngestError` with ``REASON``; the service quarantines it with that reason.
"""
from __future__ import annotations

from pipeline.ingest.base import IngestError, IngestOptions, ParseResult, SourceFile

FORMAT = "jb2008_indices"
REASON = ("JB2008 indices not used by rgtops' density models (NRLMSISE-00, Harris-Priester, TMLA "
          "exponential): refused deliberately")


def _kind(head: bytes) -> str | None:
    h = head.lstrip()
    if h.startswith(b"DTC ") and len(h.split(b"\n", 1)[0].split()) == 27:
        return "DTCFILE (hourly dTc)"
    if b"F10, S10, M10, Y10" in head[:600] or b"JulianDay  F10   F81c  S10" in head[:4000]:
        return "SOLFSMY (F10/S10/M10/Y10)"
    return None


def detect(head: bytes, name: str) -> bool:
    return _kind(head) is not None


def parse(data: bytes, source: SourceFile, options: IngestOptions | None = None) -> ParseResult:
    kind = _kind(data[:4000]) or "JB2008 index file"
    raise IngestError(source.name, 0, f"{kind}: {REASON}",
                      "CelesTrak SW-All.csv / CSSI, DRAO fluxtable, GFZ Kp_ap_Ap_SN_F107 or MSAFE for F10.7/Ap")
