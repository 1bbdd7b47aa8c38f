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
    # exact); against the 20x20 + drag propagation it was 0.006 mm / 1.3 um/s, the integrator noise of
    # its own 1 s output. Tolerances 2x the measurement, ~1500x inside the 1 mm the issue asks.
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
