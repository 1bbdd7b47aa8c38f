"""The GLAS roll algorithm: the roll angle that points the laser at the reference ground track.

Method: seed 002 (Gold et al. 1998, "GLAS Spacecraft Pointing Study", CCAR memo of 05/12/98),
"Roll Algorithm" steps 1-7, with the conventions of DESIGN.md ("Orbit frame for pointing"):

1. Inputs: the satellite position ρ and velocity V (GCRF, m and m/s) at each epoch, the reference
   ground-track points g_i (Earth-fixed ITRF, m, with their height above the WGS84 ellipsoid), and the
   geodetic nadir n: the unit WGS84 ellipsoid normal through the sub-satellite point, pointing *down*.
2. Horizontal velocity (memo eq. 1): V_h = (n × V) × n, with V the *inertial* (GCRF) velocity.
3. Pointing vectors (eq. 2): c_i = g_i − ρ, and the pointer p_i = c_i · V̂_h, zero when c_i is normal
   to V_h (the point lies in the roll plane, the plane through ρ spanned by n and n × V_h).
4. g* = the track point where the pointer is zero, found by interpolation along the track: the
   track is the cubic Lagrange curve through 4 consecutive points parametrized by cumulative chord
   length; the pointer along it is then exactly a cubic, whose root in the bracketing interval is
   found by safeguarded Newton iteration. c* = g* − ρ.
5. β = the angle between c* and n.
6.-7. Sign (eqs. 5-7): H = n × V_h, β_now = sign(−c* · H) · β. With the orbit frame Z_o = n,
   X_o = V̂_h, Y_o = Z_o × X_o = Ĥ this is β = atan2(−c* · Y_o, c* · n): positive β tilts the
   boresight toward −Y_o (the orbit-normal side), boresight = cos β · n − sin β · Y_o.

All geometry is done in ITRF *axes*: ρ and V are rotated with the GCRF → ITRF matrix of
``ops.frames`` at each epoch (V is the GCRF velocity expressed in ITRF axes, not the ITRF velocity),
so the reference points need no rotation; dot and cross products are invariant under the rotation,
so this is exactly the memo's ECI computation.

Cost: O(N + M) for N epochs and M track points — a moving window along the track (the bracketing
index advances from the previous epoch's; no search over the whole track per epoch), in a numba
kernel. The crossover (roll through zero at maximum roll rate) needs no special case on the ground
with a dense (1 Hz) reference track.

Per epoch a status: ``ok``; ``no_track`` (the roll plane does not cross the track inside its span —
before its start or after its end); ``track_gap`` (the crossing falls in a gap between track pieces:
consecutive points further apart than ``max_gap_factor`` × the median spacing); ``roll_limit``
(|β| above the limit: the track is not reachable). Only ``ok`` rows carry a roll.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ops import frames
from ops.geodesy import ecef_to_geodetic, geodetic_normal

ARCSEC_PER_RAD = 180.0 * 3600.0 / np.pi
STATUS_OK, STATUS_NO_TRACK, STATUS_TRACK_GAP, STATUS_ROLL_LIMIT = 0, 1, 2, 3
STATUS_NAMES = ("ok", "no_track", "track_gap", "roll_limit")


@dataclass(frozen=True)
class RollGeometry:
    """The orbit frame at N epochs, in ITRF axes: ρ (m), inertial V (m/s), n = Z_o (down), X_o, Y_o."""

    rho_m: np.ndarray
    vel_mps: np.ndarray
    n: np.ndarray
    x_o: np.ndarray
    y_o: np.ndarray
    gcrf_to_itrf: np.ndarray   # (N,3,3)


@dataclass(frozen=True)
class RollProfile:
    """Per epoch: roll β (arcsec, DESIGN.md sign), the target g* (ITRF m and geodetic), the status code
    (index into ``STATUS_NAMES``) and the fractional index of g* along the track."""

    t_tt_s: np.ndarray
    roll_arcsec: np.ndarray
    target_itrf_m: np.ndarray
    target_lat_deg: np.ndarray
    target_lon_deg: np.ndarray
    target_h_m: np.ndarray
    status: np.ndarray          # int8 codes
    track_index: np.ndarray     # fractional index of g* (NaN when not found)

    @property
    def status_names(self) -> np.ndarray:
        return np.asarray(STATUS_NAMES, dtype=object)[self.status]


def geodetic_nadir(r_itrf_m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit geodetic nadir (down-pointing WGS84 ellipsoid normal through the sub-satellite point), in
    Earth-fixed axes, with the sub-satellite geodetic latitude and longitude (rad)."""
    lat, lon, _ = ecef_to_geodetic(np.atleast_2d(r_itrf_m))
    return -geodetic_normal(lat, lon), lat, lon


def roll_geometry(t_tt_s, r_gcrf_m, v_gcrf_mps, gcrf_to_itrf: np.ndarray | None = None) -> RollGeometry:
    """Orbit frame of DESIGN.md at TT epochs from GCRF states (memo step 2, eq. 1), in ITRF axes."""
    t = np.atleast_1d(np.asarray(t_tt_s, float))
    m = frames.gcrf_to_itrf_matrix(t) if gcrf_to_itrf is None else np.asarray(gcrf_to_itrf, float)
    rho = np.einsum("nij,nj->ni", m, np.atleast_2d(np.asarray(r_gcrf_m, float)))
    vel = np.einsum("nij,nj->ni", m, np.atleast_2d(np.asarray(v_gcrf_mps, float)))
    n, _, _ = geodetic_nadir(rho)
    vh = np.cross(np.cross(n, vel), n)                     # memo eq. 1
    x_o = vh / np.linalg.norm(vh, axis=1)[:, None]
    y_o = np.cross(n, x_o)                                 # = Ĥ, memo eq. 5
    return RollGeometry(rho, vel, n, x_o, y_o, m)


def roll_to_target(rho_m, n, y_o, target_m) -> np.ndarray:
    """Signed roll (rad) of the pointing vector c = target − ρ about X_o (memo steps 5-7):
    β = atan2(−c·Y_o, c·n) — exact when c lies in the roll plane."""
    c = np.asarray(target_m, float) - rho_m
    return np.arctan2(-np.einsum("ij,ij->i", c, y_o), np.einsum("ij,ij->i", c, n))


@njit(cache=True)
def _lagrange4(s, x):
    """Lagrange basis weights L_m(x) on 4 nodes s and their derivatives."""
    w = np.empty(4)
    dw = np.empty(4)
    for a in range(4):
        num = 1.0
        den = 1.0
        d = 0.0
        for b in range(4):
            if b != a:
                den *= s[a] - s[b]
                num *= x - s[b]
        for b in range(4):
            if b != a:
                prod = 1.0
                for c in range(4):
                    if c != a and c != b:
                        prod *= x - s[c]
                d += prod
        w[a] = num / den
        dw[a] = d / den
    return w, dw


@njit(cache=True)
def _acquire(rho_k, xo_k, g, seg_id, ep, t_k, window_s):
    """Nearest track point flown in the satellite's direction (tangent · X_o > 0.7): O(M), used only to
    start and to re-acquire after losing the track (the direction test avoids locking onto a crossing pass).
    Points with a time tag ``ep`` (NaN = none) more than ``window_s`` from the epoch ``t_k`` are not
    candidates: near the poles the revolution flown a day later (the near-repeat) passes as close as the
    one being flown. Without any candidate in the window, the nearest of all."""
    m = g.shape[0]
    for attempt in range(2):
        use_time = attempt == 0
        best = -1
        dbest = np.inf
        for j in range(m - 1):
            if seg_id[j] != seg_id[j + 1]:
                continue
            if use_time and not np.isnan(ep[j]) and abs(ep[j] - t_k) > window_s:
                continue
            tx = g[j + 1, 0] - g[j, 0]
            ty = g[j + 1, 1] - g[j, 1]
            tz = g[j + 1, 2] - g[j, 2]
            tn = np.sqrt(tx * tx + ty * ty + tz * tz)
            if tn == 0.0 or (tx * xo_k[0] + ty * xo_k[1] + tz * xo_k[2]) < 0.7 * tn:
                continue
            dx = g[j, 0] - rho_k[0]
            dy = g[j, 1] - rho_k[1]
            dz = g[j, 2] - rho_k[2]
            d = dx * dx + dy * dy + dz * dz
            if d < dbest:
                dbest = d
                best = j
        if best >= 0:
            return best
    return 0


@njit(cache=True)
def _pointer(g, j, rho_k, xo_k):
    return ((g[j, 0] - rho_k[0]) * xo_k[0] + (g[j, 1] - rho_k[1]) * xo_k[1]
            + (g[j, 2] - rho_k[2]) * xo_k[2])


@njit(cache=True)
def _roll_kernel(rho, xo, n_dn, yo, g, s_track, seg_id, tan_limit, reacquire_every,
                 out_target, out_idx, out_status, ep, t_ep, acquire_window_s):
    n_ep = rho.shape[0]
    m = g.shape[0]
    nodes = np.empty(4)
    pw = np.empty(4)
    j = 0
    last_acq = -(1 << 30)
    lost = True
    for k in range(n_ep):
        out_idx[k] = np.nan
        if lost and k - last_acq >= reacquire_every:
            j = _acquire(rho[k], xo[k], g, seg_id, ep, t_ep[k], acquire_window_s)
            if j > m - 2:
                j = m - 2
            last_acq = k
        # moving window: bring j to the bracket p(j) <= 0 < p(j+1), starting from the last epoch's j
        steps = 0
        pj = _pointer(g, j, rho[k], xo[k])
        while steps <= 4 * m:
            if pj > 0.0:
                if j == 0:
                    break
                j -= 1
                pj = _pointer(g, j, rho[k], xo[k])
            else:
                if j + 1 >= m:
                    break
                pn = _pointer(g, j + 1, rho[k], xo[k])
                if pn > 0.0:
                    break
                j += 1
                pj = pn
            steps += 1
        lost = True
        if j + 1 >= m or pj > 0.0:
            out_status[k] = 1   # no_track
            continue
        if seg_id[j] != seg_id[j + 1]:
            out_status[k] = 2   # track_gap
            continue
        # 4-point window inside the piece containing the bracket [j, j+1]
        lo = j - 1
        if lo < 0 or seg_id[lo] != seg_id[j]:
            lo = j
        hi = lo + 3
        while hi >= m or seg_id[hi] != seg_id[j]:
            hi -= 1
        lo = hi - 3
        if lo < 0 or seg_id[lo] != seg_id[j]:
            # piece shorter than 4 points: linear
            p1 = _pointer(g, j + 1, rho[k], xo[k])
            f = pj / (pj - p1)
            for c in range(3):
                out_target[k, c] = g[j, c] + f * (g[j + 1, c] - g[j, c])
            out_idx[k] = j + f
        else:
            for a in range(4):
                nodes[a] = s_track[lo + a] - s_track[j]
                pw[a] = _pointer(g, lo + a, rho[k], xo[k])
            a_br = 0.0
            b_br = nodes[j + 1 - lo]
            pa = pw[j - lo]
            pb = pw[j + 1 - lo]
            x = a_br + (b_br - a_br) * pa / (pa - pb)     # linear start
            for it in range(40):
                w, dw = _lagrange4(nodes, x)
                f = 0.0
                df = 0.0
                for a in range(4):
                    f += w[a] * pw[a]
                    df += dw[a] * pw[a]
                if f <= 0.0:
                    a_br = x
                else:
                    b_br = x
                xn = x - f / df if df != 0.0 else 0.5 * (a_br + b_br)
                if not (a_br <= xn <= b_br):
                    xn = 0.5 * (a_br + b_br)
                if abs(xn - x) < 1e-7:   # metres of chord length
                    x = xn
                    break
                x = xn
            w, dw = _lagrange4(nodes, x)
            for c in range(3):
                acc = 0.0
                for a in range(4):
                    acc += w[a] * g[lo + a, c]
                out_target[k, c] = acc
            out_idx[k] = j + x / (s_track[j + 1] - s_track[j])
        # roll limit: |c·Y_o| > tan(limit) · (c·n)
        cy = 0.0
        cn = 0.0
        for c in range(3):
            d = out_target[k, c] - rho[k, c]
            cy += d * yo[k, c]
            cn += d * n_dn[k, c]
        if cn <= 0.0 or abs(cy) > tan_limit * cn:
            out_status[k] = 3   # roll_limit
            for c in range(3):
                out_target[k, c] = np.nan
            out_idx[k] = np.nan
            continue
        out_status[k] = 0
        lost = False


def track_pieces(track_itrf_m, max_gap_factor: float = 5.0) -> tuple[np.ndarray, np.ndarray]:
    """Cumulative chord length (m) along the track and a piece id per point: a new piece starts after a
    step longer than ``max_gap_factor`` × the median step (a gap, or the jump between two tracks)."""
    g = np.asarray(track_itrf_m, float)
    step = np.linalg.norm(np.diff(g, axis=0), axis=1)
    med = np.median(step) if step.size else 0.0
    gap = step > max_gap_factor * med
    seg = np.concatenate([[0], np.cumsum(gap)]).astype(np.int64)
    s = np.concatenate([[0.0], np.cumsum(step)])
    return s, seg


ACQUIRE_WINDOW_S = 1500.0      # a quarter of a LEO revolution: the pass being flown, not the one a day later


def roll_profile(t_tt_s, r_gcrf_m, v_gcrf_mps, track_itrf_m, *, gcrf_to_itrf: np.ndarray | None = None,
                 roll_limit_deg: float = 5.0, max_gap_factor: float = 5.0,
                 reacquire_every: int = 30, geometry: RollGeometry | None = None,
                 track_epoch_tt_s=None, acquire_window_s: float = ACQUIRE_WINDOW_S) -> RollProfile:
    """GLAS roll (memo steps 1-7) at each epoch of a GCRF ephemeris toward an ITRF reference track.

    t_tt_s (N,) increasing TT seconds; r_gcrf_m, v_gcrf_mps (N,3) GCRF; track_itrf_m (M,3) the
    reference points in the order the satellite flies them (time order), each at its height above the
    ellipsoid (topography included). Returns a :class:`RollProfile`; rows whose status is not ``ok``
    carry NaN roll and target. ``geometry``: a precomputed :func:`roll_geometry` of the same epochs
    (then the states may be None). The window is acquired at the first epoch (nearest track point flown in
    the same direction, O(M)) and re-acquired at most every ``reacquire_every`` epochs while the track
    is lost (status not ``ok``), so a profile that is ``ok`` throughout costs O(N + M). After losing
    the track (epochs beyond its ends), re-acquisition can lock onto another rev of the same track
    where revs converge near the poles within the roll limit: give a track that covers the epochs.
    ``track_epoch_tt_s`` (M,) the points' time tags (TT s, NaN = untagged; an RGT set's tags mapped
    into the current cycle): then (re-)acquisition only considers points tagged within
    ``acquire_window_s`` of the epoch — seen on the demo's day 22 at 86° latitude, where the pass flown
    a day later (1° of longitude west, 25-day repeat) was 0.01 km nearer than the right one and the
    first 7 minutes pointed 5° off.
    """
    t = np.atleast_1d(np.asarray(t_tt_s, float))
    geo = geometry if geometry is not None else roll_geometry(t, r_gcrf_m, v_gcrf_mps, gcrf_to_itrf)
    g = np.ascontiguousarray(np.asarray(track_itrf_m, float))
    if g.ndim != 2 or g.shape[1] != 3 or g.shape[0] < 2:
        raise ValueError("reference track must be an (M>=2, 3) array of ITRF metres")
    s, seg = track_pieces(g, max_gap_factor)
    n_ep = t.size
    target = np.full((n_ep, 3), np.nan)
    idx = np.full(n_ep, np.nan)
    status = np.zeros(n_ep, np.int8)
    ep = (np.full(g.shape[0], np.nan) if track_epoch_tt_s is None
          else np.ascontiguousarray(np.asarray(track_epoch_tt_s, float)))
    if ep.shape != (g.shape[0],):
        raise ValueError("track_epoch_tt_s must give one time tag (or NaN) per track point")
    if n_ep:
        _roll_kernel(np.ascontiguousarray(geo.rho_m), np.ascontiguousarray(geo.x_o),
                     np.ascontiguousarray(geo.n), np.ascontiguousarray(geo.y_o), g, s, seg,
                     float(np.tan(np.deg2rad(roll_limit_deg))), int(reacquire_every), target, idx, status,
                     ep, t, float(acquire_window_s))
    ok = status == STATUS_OK
    beta = np.full(n_ep, np.nan)
    beta[ok] = roll_to_target(geo.rho_m[ok], geo.n[ok], geo.y_o[ok], target[ok])
    lat = np.full(n_ep, np.nan)
    lon = np.full(n_ep, np.nan)
    h = np.full(n_ep, np.nan)
    good = status == STATUS_OK
    if good.any():
        la, lo, hh = ecef_to_geodetic(target[good])
        lat[good], lon[good], h[good] = np.rad2deg(la), np.rad2deg(lo), hh
    return RollProfile(t, beta * ARCSEC_PER_RAD, target, lat, lon, h, status, idx)
