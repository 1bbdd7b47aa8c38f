"""``predicted_ephemeris`` stored every ``prediction.store_step_s`` (issue 15): the one reader,
``pipeline.ephemeris_io.read_predicted``, gives back the 1 s product grid by Hermite interpolation.
Truth: two-body states written from first principles (``tests/kepler.py``, independent of ops/)."""
from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest

from kepler import kepler_states
from pipeline.ephemeris_io import read_predicted
from pipeline.stages.prediction import stored_rows
from schemas import base as schemas

D0_TT_S = 812_505_669.184   # 2025-10-01T00:00:00Z in TT seconds since J2000 (any float epoch will do)


def _write(wh, t, r, v, step_s):
    n = t.size
    lab = (np.datetime64("2025-10-01T00:00:00", "ns") + np.round((t - t[0]) * 1e9).astype("timedelta64[ns]"))
    tab = pa.table({
        "object_id": pa.array(["L99"] * n), "epoch_utc": pa.array(lab).cast(schemas.TS_UTC), "epoch_tt_s": t,
        "x_m": r[:, 0], "y_m": r[:, 1], "z_m": r[:, 2], "vx_mps": v[:, 0], "vy_mps": v[:, 1], "vz_mps": v[:, 2],
        "interp_step_s": pa.array([step_s] * n, pa.float64())})
    wh.write("predicted_ephemeris", schemas.get("predicted_ephemeris").conform(tab), date="2025-10-01")


def test_stored_every_30_s_reads_back_the_1_s_grid_within_a_micrometre_of_two_body_truth(warehouse):
    t_full = D0_TT_S + np.arange(0.0, 2 * 86400.0 - 1e-9, 1.0)       # the prediction stage's grid
    r_true, v_true = kepler_states(t_full)
    keep = stored_rows(t_full.size, 1.0, 30.0)
    assert keep[-1] == t_full.size - 1 and np.all(np.diff(keep)[:-1] == 30)
    _write(warehouse, t_full[keep], r_true[keep], v_true[keep], 1.0)
    assert warehouse.read("predicted_ephemeris").num_rows == keep.size == 5761
    p = read_predicted(warehouse, "2025-10-01", "L99")
    assert np.array_equal(p.t_tt_s, t_full)                            # the same floats, not just close
    dr = np.linalg.norm(p.r_gcrf_m - r_true, axis=1).max()
    dv = np.linalg.norm(p.v_gcrf_mps - v_true, axis=1).max()
    print(f"30 s -> 1 s by 6-point Hermite on a two-body LEO orbit: max |dr| {dr * 1e3:.2e} mm, "
          f"max |dv| {dv * 1e6:.2e} um/s")
    # Measured 3.4e-4 mm and 0.018 um/s here (the interpolation error itself: the two-body truth is
    # exact); against the demo's 20x20 + drag propagation 0.0076 mm / 1.48 um/s, the integrator noise
    # of its own 1 s output (the test below). Tolerances 2x the measurement, ~1500x inside the 1 mm the issue asks.
    assert dr < 7e-7 and dv < 4e-8
    assert np.array_equal(p.r_gcrf_m[keep], r_true[keep])              # stored epochs keep their values
    with pytest.raises(ValueError):
        p.r_gcrf_m[0, 0] = 0.0                                         # shared (memoized): read-only
    assert read_predicted(warehouse, "2025-10-01", "L99") is p


def test_rows_without_interp_step_are_the_product_grid(warehouse):
    t = D0_TT_S + np.arange(0.0, 600.0, 10.0)
    r, v = kepler_states(t)
    _write(warehouse, t, r, v, None)                                   # a v1 partition
    p = read_predicted(warehouse, "2025-10-01", "L99")
    assert np.array_equal(p.t_tt_s, t) and np.array_equal(p.r_gcrf_m, r)


@pytest.mark.parametrize("store_step_s, mm_limit, umps_limit", [(30.0, 0.015, 3.0), (60.0, 0.045, 0.45)])
def test_stored_grid_reads_back_the_demo_force_model_propagation(warehouse, store_step_s, mm_limit, umps_limit):
    """The README's storage figure (Performance, `predicted_ephemeris` row): one day of the demo mission's
    own prediction (20x20 EGM2008, NRLMSISE-00 on the constant fallback, Sun/Moon) at the stage's 1 s
    grid, stored every 30 s / 60 s and read back by ``read_predicted``, against that 1 s propagation.
    Measured 0.0076 mm and 1.48 um/s (30 s), 0.0226 mm and 0.22 um/s (60 s): at 30 s the integrator's
    own noise in the 1 s output (dense output between its steps) dominates the velocity, which is why it
    is no better than at 60 s. Limits 2x the measurement; the issue asks < 1 mm."""
    from ops import propagator as prop
    from pipeline import config as cfgmod
    from pipeline.stages.orbit_fit import mission_force_and_spacecraft

    cfg = cfgmod.load_mission(None, ["atmosphere.space_weather=\"constants\""])
    force, craft, sw = mission_force_and_spacecraft(cfg, warehouse)
    t = D0_TT_S + np.arange(0.0, 86400.0 + 0.5, 1.0)
    r0, v0 = kepler_states(t[:1], a_m=6968137.0, e=0.0012, inc_deg=94.0)
    tr = prop.propagate(float(t[0]), r0[0], v0[0], t, force, craft, space_weather=sw)
    keep = stored_rows(t.size, 1.0, store_step_s)
    _write(warehouse, t[keep], tr.r_m[keep], tr.v_mps[keep], 1.0)
    p = read_predicted(warehouse, "2025-10-01", "L99")
    assert np.array_equal(p.t_tt_s, t)
    dr = np.linalg.norm(p.r_gcrf_m - tr.r_m, axis=1).max()
    dv = np.linalg.norm(p.v_gcrf_mps - tr.v_mps, axis=1).max()
    print(f"\n{store_step_s:.0f} s -> 1 s vs the demo force model's 1 s propagation: max |dr| {dr * 1e3:.4f} mm, "
          f"max |dv| {dv * 1e6:.2f} um/s")
    assert dr < mm_limit * 1e-3 and dv < umps_limit * 1e-6
