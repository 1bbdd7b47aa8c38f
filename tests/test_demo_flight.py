"""The demo spacecraft flies its own ground-track maintenance (pipeline.demo.fly_with_maintenance), so a
long demo backfill stays on its reference track the way a real mission does.

Checked on 40 days of the demo mission (60 s samples): the executed Hohmann pairs, the maneuver flags, and
the ground-track error of the flown orbit on the grid the ``nodes`` stage uses (ops.nodes +
ops.nodes.ground_track_error, independent of the planner's own offset model)."""
from __future__ import annotations

import numpy as np
import pytest

from ops import timescales as ts
from ops.nodes import find_nodes
from pipeline import config as cfgmod
from pipeline.demo import _displaced_state, fly_with_maintenance, reference_start
from pipeline.spaceweather_io import builtin_series

DAYS = 40

# one worker flies the 40 days once for every test of the module (xdist hands ungrouped tests out one by
# one: both workers each flew them, 18 s apiece)
pytestmark = pytest.mark.xdist_group("demo_flight")


@pytest.fixture(scope="module")
def flown():
    cfg = cfgmod.load_mission(None, [f"mission.days={DAYS}"])
    (t0, r0, v0), grid, _ = reference_start(cfg)            # as the demo flies: from RGT 1's node, on its grid
    ra, va = _displaced_state(cfg, t0, r0, v0)
    t_out = t0 - 86400.0 + 60.0 * np.arange(int((DAYS + 1) * 1440))
    return cfg, fly_with_maintenance(cfg, t0, ra, va, t_out, space_weather=builtin_series(), grid=grid), grid


def test_burns_are_spaced_maintenance_pairs(flown):
    """Each maneuver is a Hohmann pair (two prograde burns half a revolution apart, the memo/Lee pair) and
    maneuvers come a maintenance cycle apart (about 11 days for ±1 km at 590 km), not every day: a replan
    the day after a burn, past the restart point but already drifting west, must not add a burn
    (ops.plan_verify: the east edge needs an eastward drift)."""
    cfg, f, grid = flown
    t = np.array([b[0] for b in f.burns])
    dv_t = np.array([b[1][1] for b in f.burns])
    # the README's figure: 4 maneuvers (8 burns) in 40 days, one a cycle of ~11 days (measured 4)
    assert t.size == 8, t.size
    pair_gap = np.diff(t)[::2]
    assert np.all(np.abs(pair_gap - 2840.0) < 200.0), pair_gap      # half a nodal period (~95 min / 2)
    assert np.all(dv_t > 0) and np.all(dv_t < 0.1), dv_t                # raises of a few cm/s
    gaps_days = np.diff(t[::2]) / 86400.0
    assert gaps_days.min() > 5.0, gaps_days
    # README (Start here): the first burn on 2025-10-05, then about every 11 days (measured mean of the
    # 3 gaps printed; limit a factor 2 either way). 2025-10-01T00:00:00 UTC = 812505669.184 s TT past
    # J2000 (TT − UTC = 69.184 s since 2017).
    first_day = int((t[0] - 812_505_669.184) // 86400.0)
    print(f"\nfirst burn on day {first_day} after 2025-10-01; maneuver gaps {np.round(gaps_days, 2)} days")
    assert first_day == 4, first_day
    assert 5.5 < gaps_days.mean() < 22.0, gaps_days
    # the 'M' flag is on the first sample at or after each burn, nowhere else
    flagged = np.flatnonzero(f.maneuver)
    expect = np.searchsorted(f.t_tt_s, t)
    assert sorted(set(expect.tolist())) == flagged.tolist()


def test_flown_ground_track_stays_near_the_band(flown):
    """Ground-track error of the flown orbit at every ascending node of the 40 days, on the RGT grid the
    nodes stage uses (each node against its RGT's node longitude). Bound: the ±1 km band
    the README claims (the planner keeps the periodic node-longitude variations of the 20×20 field
    inside it with its margin; measured −907 .. +861 m, so the 1 % burn execution errors fit inside
    it). Without the maneuvers the offset leaves the band in about two weeks (~20 m/day of decay at
    590 km)."""
    cfg, f, grid = flown
    from ops.nodes import ground_track_error

    nc = find_nodes(f.t_tt_s, f.r_m, f.v_mps)
    asc = np.flatnonzero(nc.ascending)
    tn, lon = nc.t_tt_s[asc], nc.lon_deg[asc]
    rev = grid.rev_of(tn)
    err = ground_track_error(lon, rev, grid).error_m
    print(f"flown ground-track error over {DAYS} days: {err.min():.0f} .. {err.max():.0f} m, "
          f"{len(f.burns) // 2} maneuvers")
    assert np.abs(err).max() < 1000.0, (err.min(), err.max())
    assert ts.tt_s_to_utc(np.array([tn[-1]]))[0] > ts.tt_s_to_utc(np.array([tn[0] + 39 * 86400.0]))[0]
