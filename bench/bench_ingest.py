"""Ingest throughput: rows/s including the frame conversion (ITRF → GCRF, IAU 2006/2000A + EOP).

Run: ``.venv/bin/python bench/bench_ingest.py``. Measured, in this process:
1. ``sp3.parse`` of the 10-day Sentinel-3A SP3 (13 109 epochs): fixed-column numpy parsing + time scales +
   GCRF and ITRF states — the ephemeris rows/s the issue's goal (≥ 100 000 rows/s) is about;
2. the baseline in the same process: a plain per-line Python reader of the same records (float() on the
   fixed columns, no time or frame work), to show what the vectorized reader costs relative to it;
3. the frame conversion alone (ops.frames.transform_state, 13 109 epochs);
4. ``ingest_files`` end to end (parse, partition by day, Parquet + checksums + fsync, ingest_log, catalog);
5. ``SW-All.csv`` through ``ingest_files`` if the space-weather parser is installed.
"""
from __future__ import annotations

import hashlib
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from ops import frames  # noqa: E402
from pipeline.ingest import registry, sp3  # noqa: E402
from pipeline.ingest.base import IngestOptions, SourceFile  # noqa: E402
from pipeline.ingest.service import ingest_files  # noqa: E402
from pipeline.warehouse import Warehouse  # noqa: E402

DATA = ROOT.parent / "shared" / "data"
S3A = DATA / "ephemeris" / "sp3" / "ssas3a20.b18358.e19003.DG_.sp3"
SW = DATA / "flux" / "SW-All.csv"
GOAL = 100_000


def best(fn, n=5):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return min(ts), out


def naive_sp3(data: bytes):
    rows = []
    for ln in data.decode().splitlines():
        if ln.startswith("P") or ln.startswith("V"):
            rows.append((float(ln[4:18]), float(ln[18:32]), float(ln[32:46])))
    return rows


def main() -> int:
    data = S3A.read_bytes()
    src = SourceFile(S3A.name, str(S3A), hashlib.sha256(data).hexdigest())
    sp3.parse(data, src, IngestOptions())  # warm-up: imports, EOP and leap-second tables
    t_parse, res = best(lambda: sp3.parse(data, src, IngestOptions()))
    n = res.rows
    t_naive, _ = best(lambda: naive_sp3(data))
    tab = res.tables["ephemeris"]
    tt = tab.column("epoch_tt_s").to_numpy()
    r = np.column_stack([tab.column(c).to_numpy() for c in ("x_itrf_m", "y_itrf_m", "z_itrf_m")])
    v = np.column_stack([tab.column(c).to_numpy() for c in ("vx_itrf_mps", "vy_itrf_mps", "vz_itrf_mps")])
    t_frame, _ = best(lambda: frames.transform_state(tt, r, v, "ITRF", "GCRF"))

    def full():
        with tempfile.TemporaryDirectory() as d:
            o = ingest_files(Warehouse(Path(d) / "wh"), [S3A])[0]
            assert o.status == "accepted", o.reason
            return o.rows
    t_full, _ = best(full, 3)

    print(f"Sentinel-3A SP3, {n} epochs")
    print(f"  sp3.parse incl. time scales + ITRF→GCRF : {t_parse * 1e3:8.1f} ms  {n / t_parse:10.0f} rows/s "
          f"(goal {GOAL}: {'met' if n / t_parse >= GOAL else 'NOT met'})")
    print(f"  baseline: per-line Python float() only  : {t_naive * 1e3:8.1f} ms  {n / t_naive:10.0f} rows/s "
          f"(vectorized parse+frames / baseline time = {t_parse / t_naive:.2f})")
    print(f"  frame conversion alone                  : {t_frame * 1e3:8.1f} ms  {n / t_frame:10.0f} rows/s "
          f"({t_frame / t_parse:.0%} of parse)")
    print(f"  ingest_files end to end (write, log)    : {t_full * 1e3:8.1f} ms  {n / t_full:10.0f} rows/s "
          f"(ratio to parse time {t_full / t_parse:.2f})")
    if SW.exists() and any(m.FORMAT == "celestrak_sw" for m in registry.format_modules()):
        def sw():
            with tempfile.TemporaryDirectory() as d:
                o = ingest_files(Warehouse(Path(d) / "wh"), [SW])[0]
                assert o.status == "accepted", o.reason
                return o.rows
        t_sw, rows = best(sw, 3)
        print(f"SW-All.csv ingest_files end to end        : {t_sw * 1e3:8.1f} ms  {rows / t_sw:10.0f} rows/s "
              f"({rows} rows)")
    else:
        print("SW-All.csv: skipped (space-weather parser celestrak_sw not installed or file absent)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
