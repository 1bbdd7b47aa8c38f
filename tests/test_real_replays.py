"""The README's SPOT-5 and Jason-2 replay rows on real days (issue 16, issue 19: a figure the README
claims is a test at that figure): the IDS/CNES DORIS precise orbits of SPOT-5
(../shared/data/ephemeris/sp3/ssasp501.b10170.e10181.D__.sp3, L94) and Jason-2
(grgja203.b08243.e08247.D_S.sp3, L27) through orbit_fit → prediction → prediction_check with their
mission configs, and SPOT-5's real unflagged maneuver of 2010-06-28 found by the fit of 2010-06-29.

The truth is the precise orbit itself (an independent product: CNES/GRGS's DORIS orbit
determination). The one departure from the configs: predictions at 60 s over 1.1 days (the check
compares at the 60-s ephemeris epochs; the 10-s products are not needed). Under CI=true a missing
../shared data folder fails instead of skipping."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from ci import require_path

from pipeline import config as cfgmod
from pipeline.ingest.base import IngestOptions
from pipeline.ingest.service import ingest_files
from pipeline.stages import orbit_fit, prediction, prediction_check
from pipeline.stages.base import StageContext
from pipeline.warehouse import Warehouse

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
SW = DATA / "flux" / "SW-All.csv"
MISSIONS = {
    "L94": (ROOT / "pipeline" / "missions" / "spot5.toml", DATA / "ephemeris" / "sp3" / "ssasp501.b10170.e10181.D__.sp3"),
    "L27": (ROOT / "pipeline" / "missions" / "jason2.toml", DATA / "ephemeris" / "sp3" / "grgja203.b08243.e08247.D_S.sp3"),
}
SETS = ["prediction.step_s=60.0", "prediction.days=1.1"]


@pytest.fixture(scope="module")
def warehouses(tmp_path_factory):
    out = {}
    for sat, (_, sp3) in MISSIONS.items():
        require_path(sp3), require_path(SW)
        wh = Warehouse(tmp_path_factory.mktemp(sat) / "wh")
        outs = ingest_files(wh, [SW], IngestOptions()) + ingest_files(wh, [sp3], IngestOptions(satellite=sat))
        assert [o.status for o in outs] == ["accepted", "accepted"], [o.reason for o in outs]
        out[sat] = wh
    return out


def _ctx(wh, sat, date):
    return StageContext(date, cfgmod.load_mission(MISSIONS[sat][0], SETS), wh, sat)


def _row(wh, table, date):
    t = wh.read(table, [date])
    return {c: t.column(c).to_pylist() for c in t.column_names}


def _pair(wh, sat, day, next_day):
    """Fit and predict on ``day``; the prediction against the real orbit of ``day`` over 24 h (the row
    ``prediction_check`` writes on ``next_day``). Returns (fit row, the 24-h check row)."""
    res = orbit_fit.run(_ctx(wh, sat, day))
    assert res.status == "ok", res.message
    assert prediction.run(_ctx(wh, sat, day)).status == "ok"
    chk = prediction_check.run(_ctx(wh, sat, next_day))
    assert chk.status == "ok", chk.message
    print(f"{sat} {day}: {res.message}\n  {chk.message}")
    c = _row(wh, "prediction_check", next_day)
    k = int(np.argmax(c["horizon_s"]))
    assert c["horizon_s"][k] == 86400.0 and c["n_points"][k] >= 1400      # a whole day of 60-s epochs
    return {k2: v[0] for k2, v in _row(wh, "orbit_fit", day).items()}, {k2: v[k] for k2, v in c.items()}


# (satellite, fit day, check day, fit RMS R/T/N limits m, fitted parameter and its physical range,
#  24 h limit m): the README rows, limits ~2× the measured figures (in the test's docstring)
PAIRS = [
    ("L27", "2008-09-01", "2008-09-02", (0.1, 0.25, 0.1), ("cr", 0.5, 1.0), 3.4),
    ("L94", "2010-06-21", "2010-06-22", (0.16, 0.6, 0.26), ("drag_scale", 2.0, 4.0), 14.0),
]


@pytest.mark.slow
@pytest.mark.parametrize("sat,day,next_day,rms_limits,param,limit_24h_m", PAIRS, ids=["jason2", "spot5"])
def test_fit_and_24h_prediction(warehouses, sat, day, next_day, rms_limits, param, limit_24h_m):
    """README rows, measured (the replay's 10-s products; here at 60 s):
    - Jason-2 2008-09-01/02: fit RMS R/T/N 0.05/0.12/0.05 m, C_R 0.755, along-track acceleration
      -0.158 nm/s² (fit.estimate_along_accel: without it 0.18 m along-track RMS and 5.42 m after 24 h);
      the 2008-09-01 prediction 1.67 m along-track (1.72 m 3-D) after 24 h against the real orbit.
    - SPOT-5 2010-06-21/22: fit RMS 0.08/0.29/0.13 m, drag scale 2.70 (2.5-3.4 over the replay: the
      20 m² area class is too small for SPOT-5); 7.12 m along-track (7.13 m 3-D) after 24 h.
    Limits ~2× those: the RMS per axis, the 24 h along-track and 3-D error; the fitted parameter within
    its physical range."""
    fit, chk = _pair(warehouses[sat], sat, day, next_day)
    assert all(fit[f"rms_{ax}_m"] < lim for ax, lim in zip(("radial", "along", "cross"), rms_limits)), fit
    name, lo, hi = param
    assert lo < fit[name] < hi, fit
    assert chk["max_abs_along_m"] < limit_24h_m and chk["max_3d_m"] < limit_24h_m, chk
    if sat == "L27":   # the empirical along-track term: there, and a small part of the SRP it corrects
        # (Jason-2's SRP acceleration is ~1.4e-7 m/s²: 1 nm/s² is 0.7 % of it; measured -0.158 nm/s²)
        assert fit["along_accel_estimated"] and 0.1e-9 < abs(fit["along_accel_mps2"]) < 1e-9, fit


@pytest.mark.slow
def test_spot5_real_unflagged_maneuver_is_found(warehouses):
    """README: the 2010-06-29 fit finds SPOT-5's real maneuver in the 06-28 positions, which carry no SP3
    'M' flag — "unflagged maneuver detected at 2010-06-28T18:07:56Z (residual velocity jump 8.60 mm/s,
    R/T/N +0.67/+8.57/-0.31 mm/s, 141× the noise)", an along-track raise; 5.8 h of data follow it
    (< fit.min_arc_s 6 h), so the arc before it is fitted and the stage is partial. Asserted: the epoch
    within the 60-s sampling, the jump within 1 mm/s, along-track within 1 mm/s and dominant."""
    import re

    wh = warehouses["L94"]
    res = orbit_fit.run(_ctx(wh, "L94", "2010-06-29"))
    note = _row(wh, "orbit_fit", "2010-06-29")["maneuver_note"][0]
    print(res.status, note)
    assert res.status == "partial", res.message
    m = re.search(r"unflagged maneuver detected at (\S+) \(residual velocity jump ([\d.]+) mm/s, "
                  r"R/T/N ([+-][\d.]+)/([+-][\d.]+)/([+-][\d.]+) mm/s", note)
    assert m, note
    when = np.datetime64(m.group(1).rstrip("Z"))
    assert abs((when - np.datetime64("2010-06-28T18:07:56")).astype("timedelta64[s]").astype(int)) <= 60, when
    jump, r, t, n = (float(m.group(k)) for k in range(2, 6))
    assert abs(jump - 8.60) < 1.0 and abs(t - 8.57) < 1.0 and abs(t) > 5 * max(abs(r), abs(n)), note
