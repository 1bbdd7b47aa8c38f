"""CCSDS Orbit Parameter Message 2.0 (KVN, CCSDS 502.0-B-2 section 3) with maneuver blocks, read as
**commanded maneuvers** into ``maneuver_commands`` (one row per maneuver block; ``schemas/
maneuver_commands.py``). The message is parsed whole by ``products.ccsds.opm.parse_opm`` (mandatory
keywords, order, units; a defect names the file and line); an OPM without maneuver blocks, a maneuver
in a frame other than RTN (TNW needs the state at the burn: not converted), a positive
``MAN_DELTA_MASS`` or an object other than ``--satellite`` is refused with the reason. Times: the
OPM's ``TIME_SYSTEM`` must be UTC (what rgtops writes; the parser refuses others).
"""
from __future__ import annotations

from pathlib import PurePath

import numpy as np
import pyarrow as pa

from ops import timescales as ts
from pipeline.ingest.base import IngestError, IngestOptions, ParseResult, SourceFile
from schemas import base as schema_base

FORMAT = "ccsds_opm"
_EXPECTED = "CCSDS OPM 2.0 KVN with MAN_EPOCH_IGNITION ... MAN_DV_3 blocks in MAN_REF_FRAME = RTN"


def detect(head: bytes, name: str) -> bool:
    """An OPM: the first non-comment keyword is ``CCSDS_OPM_VERS``."""
    for ln in head.decode("ascii", "replace").splitlines():
        s = ln.strip()
        if s and not s.startswith("COMMENT"):
            return s.replace(" ", "").startswith("CCSDS_OPM_VERS=")
    return False


def _line_of(data: bytes, needle: str, nth: int = 0) -> int:
    seen = 0
    for k, ln in enumerate(data.decode("ascii", "replace").splitlines(), start=1):
        if ln.strip().startswith(needle):
            if seen == nth:
                return k
            seen += 1
    return 0


def parse(data: bytes, source: SourceFile, options: IngestOptions | None = None) -> ParseResult:
    from products.ccsds.opm import OPMError, parse_opm

    fname = source.name
    try:
        m = parse_opm(data, fname)
    except OPMError as exc:
        raise IngestError(fname, exc.line, exc.reason, _EXPECTED) from None
    if not m.maneuvers:
        raise IngestError(fname, 0, "an OPM without maneuver blocks: rgtops ingests OPMs as commanded maneuvers",
                          _EXPECTED)
    sat = options.satellite if options is not None else None
    if sat and m.object_id != sat:
        raise IngestError(fname, _line_of(data, "OBJECT_ID"), f"OBJECT_ID {m.object_id!r} is not --satellite {sat!r}")
    created = np.datetime64(m.creation_utc if m.creation_utc is not None else m.epoch_utc, "ns")
    rows = []
    for k, man in enumerate(m.maneuvers):
        line = _line_of(data, "MAN_EPOCH_IGNITION", k)
        if man.ref_frame != "RTN":
            raise IngestError(fname, _line_of(data, "MAN_REF_FRAME", k),
                              f"MAN_REF_FRAME {man.ref_frame}: only RTN maneuvers are applied", _EXPECTED)
        if man.delta_mass_kg > 0 or man.duration_s < 0:
            raise IngestError(fname, line, "MAN_DELTA_MASS must be <= 0 and MAN_DURATION >= 0", _EXPECTED)
        ign = np.datetime64(man.epoch_ignition_utc, "ns")
        ign_tt = float(ts.utc_to_tt_s(np.array([ign]))[0])
        imp_tt = ign_tt + 0.5 * float(man.duration_s)
        imp = np.asarray(ts.tt_s_to_utc(np.array([imp_tt])))[0].astype("datetime64[ns]")
        rows.append({"object_id": m.object_id, "maneuver_id": f"{PurePath(fname).stem}@{str(created)[:19]}",
                     "burn_index": k + 1, "created_utc": created, "ignition_utc": ign,
                     "duration_s": float(man.duration_s), "impulse_utc": imp, "impulse_tt_s": imp_tt,
                     "dv_r_mps": float(man.dv_mps[0]), "dv_t_mps": float(man.dv_mps[1]),
                     "dv_n_mps": float(man.dv_mps[2]), "delta_mass_kg": float(man.delta_mass_kg),
                     "source_file": fname, "source_sha256": source.sha256})
    sch = schema_base.get("maneuver_commands")
    def column(f):
        v = [r[f.name] for r in rows]
        if pa.types.is_timestamp(f.type):
            return pa.array(np.array(v, "datetime64[ns]").astype(np.int64), pa.int64()).cast(f.type)
        return pa.array(v, f.type)

    table = sch.conform(pa.table({f.name: column(f) for f in sch.schema}))
    imps = np.array([r["impulse_utc"] for r in rows])
    return ParseResult({"maneuver_commands": table}, object_id=m.object_id, time_start_utc=imps.min(),
                       time_end_utc=imps.max())
