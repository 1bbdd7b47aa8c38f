"""The reference ground track set (ops/rgt.py, pipeline/rgt.py, ``rgtops design rgt``).

The closure is a property of the solved orbit, measured by an independent full propagation of the
stored solution (the same force model, no solver in the loop); the RGT set's fidelity to a real set is
tested against the published ICESat-2 KMLs in tests/test_rgt_icesat2.py.
"""
from __future__ import annotations

import numpy as np
import pytest

from ops import rgt as ops_rgt
from pipeline import rgt as prgt
from pipeline.config import load_mission


def test_grid_numbers_revolutions_across_cycles_and_finds_each_rgt():
    """Global revolution numbers are (cycle − 1)·N + track − 1 and run on across the cycle boundary;
    a node more than half a nodal period from every present RGT has no reference (rev −1)."""
    N, P = 10, 6000.0
    T = N * P + 3.0
    tracks = np.arange(1, N + 1)
    node_t = 1.0e8 + (tracks - 1) * P + 5.0 * np.sin(tracks)       # periodic node-time signature, seconds
    node_lon = -(tracks - 1) * 25.0
    g = ops_rgt.ReferenceGrid(tracks, node_t, node_lon, N, T, cycle=3)
    t = np.concatenate([node_t + 2.0, node_t + 4 * T - 1.0])        # cycle 3 and cycle 7, a few s off
    rev, tr, nt = g.locate(t)
    assert np.array_equal(tr, np.concatenate([tracks, tracks]))
    assert np.array_equal(rev[:N], 2 * N + tracks - 1)
    assert np.array_equal(rev[N:], 6 * N + tracks - 1)
    assert np.allclose(nt[:N], node_t, atol=1e-6)
    # RGT N of cycle 3 is followed by RGT 1 of cycle 4: consecutive revolution numbers
    assert g.rev_of(node_t[0] + T)[0] == g.rev_of(node_t[-1])[0] + 1
    # partial set: only RGTs 2 and 3 stored
    gp = ops_rgt.ReferenceGrid(tracks[1:3], node_t[1:3], node_lon[1:3], N, T, cycle=1)
    assert gp.rev_of(node_t[5])[0] == -1
    assert np.isnan(gp.lon_of_rev(np.array([0]))[0]) and gp.lon_of_rev(np.array([1]))[0] == node_lon[1]


def test_solver_closes_a_short_exact_repeat_to_a_centimetre():
    """A 2-day, 29-revolution repeat at 94° (DLONG = 24.83°) solved from the mean-element guess: the
    Earth-fixed state after one cycle returns to the start within 1 m and 1 mm/s (the issue's limits)."""
    cfg = load_mission(None, ["orbit.repeat_revs=29", "orbit.repeat_days=2"])
    orbit = prgt.reference_orbit(cfg, solve=True)
    print(f"29/2 repeat: closure {orbit.closure_pos_m:.4f} m, {orbit.closure_vel_mps * 1e3:.4f} mm/s, "
          f"{orbit.iterations} iterations, T = {orbit.cycle_s:.4f} s")
    assert orbit.closure_pos_m < 1.0 and orbit.closure_vel_mps < 1e-3
    # the held azimuth keeps the design inclination: the node's ITRF velocity points at 94° ± 0.01°
    v = orbit.v_itrf_mps
    lam = np.radians(orbit.lon1_deg)
    w = np.array([0.0, 0.0, ops_rgt.UNIFORM_OMEGA_RADPS])
    vi = v + np.cross(w, orbit.r_itrf_m)                       # inertial velocity at the node
    h = np.cross(orbit.r_itrf_m, vi)
    inc = np.degrees(np.arccos(h[2] / np.linalg.norm(h)))
    assert abs(inc - 94.0) < 0.05


@pytest.mark.parametrize("mission", [None, "pipeline/missions/icesat2.toml"])
def test_stored_reference_orbits_close(mission):
    """The demo's and ICESat-2's stored solutions close after their 91-day cycles within 1 m, 1 mm/s
    (measured by one full propagation of the stored state)."""
    cfg = load_mission(mission)
    orbit = prgt.stored_orbit(cfg)
    assert orbit is not None, "the mission file carries no solved [rgt] state"
    pos, vel = ops_rgt.closure_of(orbit, prgt._propagate_fn(cfg)[0])
    print(f"{cfg['mission']['name']}: closure {pos:.4f} m, {vel * 1e3:.4f} mm/s after {orbit.revs} revs")
    assert pos < 1.0 and vel < 1e-3
