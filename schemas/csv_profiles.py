"""Declared column profiles for CSV ephemerides (read by :mod:`pipeline.ingest.csv_ephem`).

A profile states everything a CSV cannot say about itself: the columns, their units, the frame and the
time scale. ``rgtops ingest --profile NAME`` forces one; otherwise a file is matched by
:attr:`CsvProfile.signature` (a regular expression for a data line) or, for ``rgtops_csv``, its header.

- ``grace_truth`` — the LEOGPS reference orbits ``reference/grc?_truth.csv`` (sammmlow/LEOGPS), one line per
  10 s, no header: ``d/m/yyyy,hh:mm:ss,x,y,z,vx,vy,vz`` with positions in **km** and velocities in **dm/s**
  (|v| ≈ 76 000 ≈ 7.6 km/s confirms dm/s), **Earth-fixed** (ITRF, as the GRACE GNV1B orbits LEOGPS takes its
  truth from are given in the Earth-fixed frame). Time scale: **GPS time** — GNV1B epochs are GPS seconds
  and LEOGPS works in GPS time throughout; this is an assumption stated here, as the file carries no
  time-system field (the alternative, UTC, would shift the epochs by 15 s in 2010). No object id in the
  file: give ``--satellite`` (e.g. ``GRACE-A``).
- ``rgtops_csv`` — what ``rgtops export ephemeris --format csv`` writes: optional ``# key: value`` comment
  lines (``# frame: GCRF`` — GCRF, EME2000, ITRF, TEME; ``# object_id: ...``; ``# time_scale: UTC``), then the
  header ``epoch_utc,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps``, then rows with ISO 8601 UTC epochs ending in ``Z``
  and SI values. Without a ``# frame:`` line GCRF is assumed (and a warning recorded).
"""
from __future__ import annotations

import re
from dataclasses import dataclass


@dataclass(frozen=True)
class CsvProfile:
    name: str
    columns: tuple[str, ...]        # the columns in order ("date_dmy", "time_hms", "epoch_iso", x.. vz)
    frame: str                      # default frame
    time_scale: str                 # UTC, TAI, TT or GPS
    position_to_m: float            # factor from the file's position unit to m
    velocity_to_mps: float          # factor from the file's velocity unit to m/s
    header: tuple[str, ...] | None  # expected header line, None if the file has none
    signature: re.Pattern | None    # a data line of this profile
    doc: str = ""


_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][-+]?\d+)?"

PROFILES = {
    "grace_truth": CsvProfile(
        name="grace_truth",
        columns=("date_dmy", "time_hms", "x", "y", "z", "vx", "vy", "vz"),
        frame="ITRF", time_scale="GPS", position_to_m=1e3, velocity_to_mps=0.1, header=None,
        signature=re.compile(rf"^\s*\d{{1,2}}/\d{{1,2}}/\d{{4}}\s*,\s*\d{{1,2}}:\d{{2}}:\d{{2}}(?:\.\d*)?"
                             rf"(?:\s*,\s*{_NUM}){{6}}\s*$"),
        doc="LEOGPS GRACE truth: d/m/yyyy,hh:mm:ss,x,y,z [km],vx,vy,vz [dm/s]; ITRF; GPS time (assumed)"),
    "rgtops_csv": CsvProfile(
        name="rgtops_csv",
        columns=("epoch_iso", "x", "y", "z", "vx", "vy", "vz"),
        frame="GCRF", time_scale="UTC", position_to_m=1.0, velocity_to_mps=1.0,
        header=("epoch_utc", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps"),
        signature=None,
        doc="rgtops export: '# frame: F' then epoch_utc,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps (ISO UTC with Z, SI)"),
}

RGTOPS_CSV_HEADER = ",".join(PROFILES["rgtops_csv"].header)


def get_profile(name: str) -> CsvProfile:
    if name not in PROFILES:
        raise KeyError(f"unknown CSV profile {name!r}; known: {', '.join(sorted(PROFILES))}")
    return PROFILES[name]
