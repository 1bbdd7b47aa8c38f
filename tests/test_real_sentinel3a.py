"""Real orbits through the daily-batch stages: the IDS/CNES-SSA DORIS precise orbit of Sentinel-3A
(../shared/data/ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3, 60 s, ITRF, TAI) with the mission config
pipeline/missions/sentinel3a.toml — orbit_fit → prediction → prediction_check on real days, and an
impulsive Δv inserted into a real day to show the unflagged-maneuver detection (issue 16).

The truth here is the precise orbit itself (an independent product: CNES's DORIS orbit determination).
Under CI=true a missing ../shared data folder fails instead of skipping."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from ci import require_path

from ops import frames, timescales
from ops import propagator as P
from pipeline import config as cfgmod
from pipeline.ingest.base import IngestOptions
from pipeline.ingest.service import ingest_files, read_ephemeris_file
from pipeline.stages import orbit_fit, prediction, prediction_check
from pipeline.stages.base import StageContext
from pipeline.warehouse import Warehouse

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
SP3_DIR = DATA / "ephemeris" / "sp3"
S3A = SP3_DIR / "ssas3a20.b18358.e19003.DG_.sp3"
SW = DATA / "flux" / "SW-All.csv"
MISSION = ROOT / "pipeline" / "missions" / "sentinel3a.toml"
# the test's only departure from the mission config: predictions at 60 s over 1.1 days (the check
# compares at the 60-s ephemeris epochs; the 10-s products are not needed here)
SETS = ["prediction.step_s=60.0", "prediction.days=1.1"]


@pytest.fixture(scope="module")
def s3a_warehouse(tmp_path_factory):
    require_path(S3A), require_path(SW)
    wh = Warehouse(tmp_path_factory.mktemp("s3a") / "wh")
    outs = ingest_files(wh, [SW], IngestOptions()) + ingest_files(wh, [S3A], IngestOptions(satellite="L74"))
    assert [o.status for o in outs] == ["accepted", "accepted"], [o.reason for o in outs]
    return wh


def _ctx(wh, date, sets=()):
    cfg = cfgmod.load_mission(MISSION, SETS + list(sets))
    return StageContext(date, cfg, wh, "L74")


def _row(wh, table, date):
    t = wh.read(table, [date])
    return {c: t.column(c).to_pylist() for c in t.column_names}


@pytest.mark.slow
def test_sentinel3a_fit_and_24h_prediction_on_real_days(s3a_warehouse):
    wh = s3a_warehouse
    fits = {}
    for d in ("2018-12-27", "2018-12-28"):
        res = orbit_fit.run(_ctx(wh, d))
        assert res.status == "ok", res.message
        fits[d] = {k: v[0] for k, v in _row(wh, "orbit_fit", d).items()}
        print(f"{d}: {res.message}")
    assert prediction.run(_ctx(wh, "2018-12-27")).status == "ok"
    chk = prediction_check.run(_ctx(wh, "2018-12-28"))
    assert chk.status == "ok", chk.message
    print(chk.message)
    c = _row(wh, "prediction_check", "2018-12-28")
    k = int(np.argmax(c["horizon_s"]))
    assert c["horizon_s"][k] == 86400.0 and c["n_points"][k] >= 1400      # a whole day of 60-s epochs
    for d, f in fits.items():
        # Measured on these days (40x40, NRLMSISE-00, Sun/Moon, SRP with C_R fitted, solid tides):
        # R/T/N 0.08-0.11 / 0.31-0.47 / 0.18-0.29 m. The DORIS orbit is good to a few cm radially: what is
        # left is our model (cannonball SRP and drag on a box-wing spacecraft, no Earth albedo/IR, no
        # empirical accelerations). Limits ~1.5x the worst day measured.
        assert f["rms_radial_m"] < 0.2 and f["rms_along_m"] < 0.75 and f["rms_cross_m"] < 0.5, f
        assert 0.3 < f["drag_scale"] < 3.0 and 1.0 < f["cr"] < 3.0, f      # physical, not absorbing junk
        assert f["maneuver_note"] == ""             # no maneuver in these days (none found in the whole file)
    # 24-h prediction error of the 2018-12-27 prediction against the real 2018-12-28 orbit: measured
    # max along-track 3.19 m, 3-D 3.19 m, RMS R/N 0.39 / 0.71 m (the same day pair as the README's replay
    # row 2018-12-28); the limit is the goal itself (≤ 5 m, 1.6x) — the replay's day pairs range
    # 2.2-7.9 m (README, Real orbits), so this asserts the good case stays good.
    assert c["max_abs_along_m"][k] < 5.0 and c["max_3d_m"][k] < 5.5
    assert c["rms_radial_m"][k] < 0.6 and c["rms_cross_m"][k] < 1.2
    # No maneuver on real days: with the detection thresholds at zero the largest velocity jump in the
    # residuals is reported: measured 0.15 mm/s (10x the noise) on 12-27, 0.13 mm/s (9x) on 12-28.
    # Limits 2x: 0.30 mm/s, 20x — still below fit.maneuver_min_dv_mps (0.5 mm/s) and at
    # fit.maneuver_k_sigma (20), the margin the README claims for the detection's thresholds.
    for d in fits:
        orbit_fit.run(_ctx(wh, d, ["fit.maneuver_min_dv_mps=0.0", "fit.maneuver_k_sigma=0.0"]))
        note = _row(wh, "orbit_fit", d)["maneuver_note"][0]
        m = re.search(r"residual velocity jump ([0-9.]+) mm/s, .*, ([0-9]+)× the noise", note)
        assert m, note
        print(f"{d}: largest residual velocity jump {m.group(1)} mm/s, {m.group(2)}x the noise")
        assert float(m.group(1)) < 0.30 and int(m.group(2)) < 20, note


def test_no_maneuver_flag_in_the_three_real_files():
    """Issue 16: these precise orbits carry no SP3 'M' flag, so a maneuver in them is only found by the
    detection (SPOT-5 holds one on 2010-06-28, README); the test below inserts one into Sentinel-3A."""
    for name, sat in (("ssas3a20.b18358.e19003.DG_.sp3", "L74"), ("ssasp501.b10170.e10181.D__.sp3", "L94"),
                      ("grgja203.b08243.e08247.D_S.sp3", "L27")):
        e = read_ephemeris_file(require_path(SP3_DIR / name), sat)
        assert e.maneuver is None or not e.maneuver.any()
        assert e.t_tt_s.size > 5000


BURN_DV_MPS = 2e-3


def _sp3_with_burn(path: Path) -> Path:
    """The real 2018-12-26 positions (and 10 min before) with a 2 mm/s along-track Δv at 06:00:30 UTC."""
    from products.sp3 import write_sp3d

    e = read_ephemeris_file(require_path(S3A), "L74")
    d0, _ = timescales.utc_day_bounds_tt_s("2018-12-27")
    keep = (e.t_tt_s >= d0 - 86400.0 - 600) & (e.t_tt_s < d0)
    t, r, v = e.t_tt_s[keep], e.r_gcrf_m[keep].copy(), e.v_gcrf_mps[keep].copy()
    t_b = d0 - 18 * 3600.0 + 30.0
    kb = int(np.searchsorted(t, t_b))
    from ops.interpolation import hermite

    rb, vb = hermite(t, r, v, np.array([t_b]))
    dv = BURN_DV_MPS * vb[0] / np.linalg.norm(vb[0])
    after = t[kb:]
    f20 = P.ForceModel(degree=20, order=20, third_body=("sun", "moon"))
    sc = P.Spacecraft(1150.0, 10.0, 2.2)
    with_dv = P.propagate(t_b, rb[0], vb[0] + dv, after, f20, sc)
    without = P.propagate(t_b, rb[0], vb[0], after, f20, sc)
    r[kb:] += with_dv.r_m - without.r_m
    v[kb:] += with_dv.v_mps - without.v_mps
    ri, vi = frames.transform_state(t, r, v, "GCRF", "ITRF")
    path.write_text(write_sp3d("L74", t, ri, vi, time_system="TAI", coord_sys="ITRF"))
    return path


@pytest.mark.slow
def test_inserted_maneuver_is_detected_and_the_arc_cut(tmp_path):
    """A 2 mm/s along-track burn inserted at 2018-12-26 06:00:30 UTC into the real Sentinel-3A positions:
    after the burn every state gets the difference of two propagations from the real state at the burn
    (with and without the Δv), the file is re-written as SP3 with no 'M' flag and ingested."""
    path = _sp3_with_burn(tmp_path / "s3a_with_burn.sp3")
    wh = Warehouse(tmp_path / "wh")
    outs = ingest_files(wh, [require_path(SW)], IngestOptions()) + ingest_files(wh, [path], IngestOptions(satellite="L74"))
    assert [o.status for o in outs] == ["accepted", "accepted"], [o.reason for o in outs]
    # Harris-Priester instead of NRLMSISE-00 (half the cost): detection needs a fitted orbit, not the best one
    fast = ["force_model.drag_model=\"harris_priester\""]
    res = orbit_fit.run(_ctx(wh, "2018-12-27", fast))
    print(res.message)
    row = {k: v[0] for k, v in _row(wh, "orbit_fit", "2018-12-27").items()}
    note = row["maneuver_note"]
    assert res.status == "ok" and "unflagged maneuver detected at 2018-12-26T06:00" in note, note
    assert note in res.message and res.warnings == [note]
    # the Δv estimate from the residual kink: 2.00 mm/s inserted, 2.00 measured (noise ~0.015 mm/s)
    dv_est = float(note.split("velocity jump ")[1].split(" mm/s")[0])
    assert abs(dv_est - 2.0) < 0.05, note
    # and how far above the noise it stands: README 129x (the noise ~0.015 mm/s); 2x either way
    snr = int(re.search(r"([0-9]+)× the noise", note).group(1))
    assert 65 <= snr <= 260, note
    # the arc after the burn (18 h) was fitted: it starts at the first epoch after 06:00:30 (06:01:23), or
    # one 60-s sample later after the thinning to fit.max_points (every 2nd point, counted from the end)
    start = np.datetime64(row["fit_start_utc"].replace(tzinfo=None), "ns")
    assert np.datetime64("2018-12-26T06:00:30") < start <= np.datetime64("2018-12-26T06:03:23"), start
    assert "(residual velocity jump 2.00 mm/s, R/T/N +0.0" in note and "/+2.00/" in note   # along-track
    rms_cut = row["rms_m"]
    # the same day fitted across the burn (detection off): the Δv spreads over the residuals
    res2 = orbit_fit.run(_ctx(wh, "2018-12-27", fast + ["fit.detect_maneuvers=false"]))
    rms_across = {k: v[0] for k, v in _row(wh, "orbit_fit", "2018-12-27").items()}["rms_m"]
    print(f"RMS with the arc cut at the detected burn {rms_cut:.2f} m, fitted across it {rms_across:.2f} m")
    assert res2.status == "ok" and rms_across > 5 * rms_cut
