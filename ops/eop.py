"""Earth-orientation parameters from the IERS ``finals2000A.all`` table shipped by ``astropy-iers-data``.

Columns used (IERS ReadMe.finals2000A): polar motion x_p, y_p (arcsec), UT1-UTC (s), LOD (ms) and the
IAU 2000A celestial-pole offsets dX, dY (mas). Bulletin B values are taken where the file has them,
Bulletin A (observed ``I`` or predicted ``P``) elsewhere.

Interpolation: 4-point Lagrange in MJD (IERS Conventions 2010, ch. 5 / Gazette 13), on UT1-TAI so that
leap-second steps in UT1-UTC are not smeared.

**Policy for epochs past the table** (recorded by :meth:`EOPTable.assess`, enforced by callers):
- epoch inside the observed span: ``observed``, no warning;
- inside the IERS prediction (flag ``P``, about one year beyond the last observation): ``predicted``,
  a warning naming how far past the last observation the epoch lies (IERS predictions drift about
  1 ms of UT1 a week: ~0.5 m at orbit radius after a week, several metres after a month);
- past the end of the table: ``extrapolated``; x_p, y_p, dX, dY held at their last value, UT1-UTC
  continued with the last LOD; a warning;
- a run **refuses** (``StaleEOPError``) when the epoch lies more than ``max_age_days`` (default 60) past
  the last *observed* row, unless the caller passes ``allow_stale=True`` (CLI ``--allow-stale-eop``).
"""
from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ops import timescales as ts

ARCSEC_TO_RAD = np.pi / (180.0 * 3600.0)
DEFAULT_MAX_AGE_DAYS = 60.0


class StaleEOPError(RuntimeError):
    """The requested epochs are too far past the last observed EOP row."""


@dataclass(frozen=True)
class EOPValues:
    """EOP at a set of epochs: radians for angles, seconds for time."""

    xp_rad: np.ndarray
    yp_rad: np.ndarray
    ut1_minus_utc_s: np.ndarray
    lod_s: np.ndarray
    dx_rad: np.ndarray
    dy_rad: np.ndarray


@dataclass(frozen=True)
class EOPAssessment:
    status: str  # observed | predicted | extrapolated
    warnings: list[str] = field(default_factory=list)
    observed_end_mjd: float = 0.0
    table_end_mjd: float = 0.0
    sha256: str = ""


@dataclass(frozen=True)
class EOPTable:
    mjd: np.ndarray
    xp_arcsec: np.ndarray
    yp_arcsec: np.ndarray
    ut1_minus_tai_s: np.ndarray
    lod_s: np.ndarray
    dx_mas: np.ndarray
    dy_mas: np.ndarray
    observed_end_mjd: float
    source: str
    sha256: str

    def at_mjd_utc(self, mjd_utc) -> EOPValues:
        """Interpolated EOP at UTC MJDs (array)."""
        m = np.atleast_1d(np.asarray(mjd_utc, dtype=float))
        end = self.mjd[-1]
        inside = np.clip(m, self.mjd[0], end)
        xp, yp, dx, dy, lod, ut1_tai = _lagrange4_many(
            self.mjd, (self.xp_arcsec, self.yp_arcsec, self.dx_mas, self.dy_mas, self.lod_s,
                       self.ut1_minus_tai_s), inside)
        past = m > end
        if past.any():  # continue UT1 with the last LOD (UT1 runs slow by LOD per day)
            ut1_tai = np.where(past, self.ut1_minus_tai_s[-1] - self.lod_s[-1] * (m - end), ut1_tai)
        utc_labels = _mjd_to_labels(m)
        ut1_utc = ut1_tai + ts.tai_minus_utc_s(utc_labels)
        return EOPValues(xp * ARCSEC_TO_RAD, yp * ARCSEC_TO_RAD, ut1_utc, lod,
                         dx * 1e-3 * ARCSEC_TO_RAD, dy * 1e-3 * ARCSEC_TO_RAD)

    def assess(self, mjd_first: float, mjd_last: float, max_age_days: float = DEFAULT_MAX_AGE_DAYS,
               allow_stale: bool = False) -> EOPAssessment:
        """Classify a span of UTC MJDs against this table and apply the stale-table policy."""
        warnings: list[str] = []
        status = "observed"
        if mjd_last > self.observed_end_mjd:
            status = "predicted"
            warnings.append(
                f"EOP: epochs reach {mjd_last - self.observed_end_mjd:.1f} d past the last observed row "
                f"(MJD {self.observed_end_mjd:.0f}); IERS predictions used")
        if mjd_last > self.mjd[-1]:
            status = "extrapolated"
            warnings.append(f"EOP: epochs pass the end of the table (MJD {self.mjd[-1]:.0f}); "
                            "polar motion held, UT1 continued with the last LOD")
        if mjd_first < self.mjd[0]:
            warnings.append(f"EOP: epochs before the table start (MJD {self.mjd[0]:.0f}); first row held")
        age = mjd_last - self.observed_end_mjd
        if age > max_age_days and not allow_stale:
            raise StaleEOPError(
                f"EOP table {self.source} ends its observations at MJD {self.observed_end_mjd:.0f}, "
                f"{age:.0f} d before the requested epochs (limit {max_age_days:.0f} d); "
                "update astropy-iers-data or pass --allow-stale-eop")
        return EOPAssessment(status, warnings, self.observed_end_mjd, float(self.mjd[-1]), self.sha256)


def _mjd_to_labels(mjd: np.ndarray) -> np.ndarray:
    ns = np.round((mjd - ts.MJD_J2000) * ts.SECONDS_PER_DAY * 1e9).astype("int64")
    return np.datetime64("2000-01-01T12:00:00", "ns") + ns.astype("timedelta64[ns]")


def _lagrange4(xg: np.ndarray, yg: np.ndarray, x: np.ndarray) -> np.ndarray:
    """4-point Lagrange interpolation on a uniform-or-not grid (vectorized)."""
    return _lagrange4_many(xg, (yg,), x)[0]


def _lagrange4_many(xg: np.ndarray, ygs, x: np.ndarray) -> list[np.ndarray]:
    """:func:`_lagrange4` of several series on the same grid and abscissae: the windows and weights
    are computed once (the same floating-point operations, so the same bits, as one call per series)."""
    n = len(xg)
    i = np.clip(np.searchsorted(xg, x) - 2, 0, n - 4)
    idx = i[:, None] + np.arange(4)[None, :]
    xs = xg[idx]
    ws = []
    for j in range(4):
        w = np.ones_like(x, dtype=float)
        for k in range(4):
            if k != j:
                w *= (x - xs[:, k]) / (xs[:, j] - xs[:, k])
        ws.append(w)
    outs = []
    for yg in ygs:
        ys = yg[idx]
        out = np.zeros_like(x, dtype=float)
        for j in range(4):
            out += ws[j] * ys[:, j]
        outs.append(out)
    return outs


def _f(s: str) -> float:
    s = s.strip()
    return float(s) if s else np.nan


def parse_finals2000a(path: Path) -> EOPTable:
    """Parse an IERS ``finals2000A.all`` / ``finals2000A.data`` file (fixed columns, ReadMe.finals2000A)."""
    raw = path.read_bytes()
    rows = []
    last_obs = -np.inf
    for line in raw.decode("ascii", "replace").splitlines():
        if len(line) < 68 or not line[58:68].strip():
            continue
        mjd = float(line[7:15])
        xp, yp, dut = _f(line[18:27]), _f(line[37:46]), _f(line[58:68])
        lod = _f(line[79:86]) * 1e-3 if line[79:86].strip() else np.nan
        dx, dy = _f(line[97:106]), _f(line[116:125])
        if len(line) >= 185 and line[134:144].strip():
            xp, yp, dut = _f(line[134:144]), _f(line[144:154]), _f(line[154:165])
            if line[165:175].strip():
                dx, dy = _f(line[165:175]), _f(line[175:185])
        if line[57] == "I" or (len(line) >= 165 and line[154:165].strip()):
            last_obs = max(last_obs, mjd)
        rows.append((mjd, xp, yp, dut, lod, dx, dy))
    a = np.array(rows, dtype=float)
    for c in (4, 5, 6):  # LOD/dX/dY missing in predictions: hold the last known value
        col = a[:, c]
        good = np.isfinite(col)
        if good.any():
            idx = np.maximum.accumulate(np.where(good, np.arange(len(col)), 0))
            col[:] = np.where(good, col, col[idx])
            col[~np.isfinite(col)] = 0.0
    labels = _mjd_to_labels(a[:, 0])
    ut1_tai = a[:, 3] - ts.tai_minus_utc_s(labels)
    return EOPTable(a[:, 0], a[:, 1], a[:, 2], ut1_tai, a[:, 4], a[:, 5], a[:, 6], float(last_obs),
                    str(path), hashlib.sha256(raw).hexdigest())


@functools.lru_cache(maxsize=4)
def load_eop(path: str | None = None) -> EOPTable:
    """The EOP table: ``path`` if given, else astropy-iers-data's ``finals2000A.all``."""
    p = Path(path) if path else ts._iers_data_dir() / "finals2000A.all"
    return parse_finals2000a(p)


# ---------------------------------------------------------------------------------------------------------
# Sub-daily EOP variations (IERS Conventions 2010, TN 36): the finals2000A values are smoothed daily values;
# the conventional pole and UT1 add (ch. 5 §5.5.1, §5.5.3)
#     (x_p, y_p) = (x, y)_IERS + (Δx, Δy)_ocean tides + (Δx, Δy)_libration
#     UT1        = UT1_IERS + ΔUT1_ocean tides
# Each variation is Σ_k [A_sin,k · sin θ_k + A_cos,k · cos θ_k] with θ_k = Σ_j N_kj · β_j over the six
# arguments β = (γ = GMST + π, l, l', F, D, Ω): the Delaunay arguments of eq. (5.43) (ERFA fal03 …
# faom03) and GMST of IAU 2006 (ERFA gmst06). Columns of each table row: N_γ, N_l, N_l', N_F, N_D, N_Ω
# followed by the amplitudes (the Doodson number in the comment identifies the row in the published
# table). Transcribed from TN 36:
#  - _TAB_8_2: Tables 8.2a (diurnal) + 8.2b (semidiurnal), ocean-tide polar motion, μas:
#    x_p sin, x_p cos, y_p sin, y_p cos — with the last digit of the interp.f reference code (as Orekit's
#    edited copy of the table carries it);
#  - _TAB_8_3: Tables 8.3a + 8.3b, ocean-tide UT1, μs: UT1 sin, UT1 cos (ΔLOD = −dΔUT1/dt · 86400 s);
#  - _TAB_5_1A: Table 5.1a, libration in polar motion (degree-2 diurnal terms), μas: x_p sin, x_p cos,
#    y_p sin, y_p cos. The table's long-period terms and secular rate are excluded, as §5.5.1.1 says
#    (they are in the observed (x, y)_IERS), and so is Table 5.1b (UT1 libration, semidiurnal, amplitudes
#    below 0.3 μs ≈ 0.15 mm at orbit radius: not transcribed).
# Time argument: TT for both the Delaunay arguments and GMST, as Orekit's IERS 2010 tidal correction does
# (UT1 − TT ≈ −69 s moves γ by 5e-3 rad: < 2 μas on these ≤ 0.4 mas terms, < 0.1 mm at orbit radius).
# ---------------------------------------------------------------------------------------------------------
_TAB_8_2 = np.array([
    [ 1, -1,  0, -2, -2, -2,    -0.05,     0.94,    -0.94,    -0.05],  # 117.655
    [ 1, -2,  0, -2,  0, -1,     0.06,     0.64,    -0.64,     0.06],  # 125.745
    [ 1, -2,  0, -2,  0, -2,     0.30,     3.42,    -3.42,     0.30],  # 125.755
    [ 1,  0,  0, -2, -2, -1,     0.08,     0.78,    -0.78,     0.08],  # 127.545
    [ 1,  0,  0, -2, -2, -2,     0.46,     4.15,    -4.15,     0.45],  # 127.555
    [ 1, -1,  0, -2,  0, -1,     1.19,     4.96,    -4.96,     1.19],  # 135.645
    [ 1, -1,  0, -2,  0, -2,     6.24,    26.31,   -26.31,     6.23],  # 135.655
    [ 1,  1,  0, -2, -2, -1,     0.24,     0.94,    -0.94,     0.24],  # 137.445
    [ 1,  1,  0, -2, -2, -2,     1.28,     4.99,    -4.99,     1.28],  # 137.455
    [ 1,  0,  0, -2,  0,  0,    -0.28,    -0.77,     0.77,    -0.28],  # 145.535
    [ 1,  0,  0, -2,  0, -1,     9.22,    25.06,   -25.06,     9.22],  # 145.545
    [ 1,  0,  0, -2,  0, -2,    48.82,   132.91,  -132.90,    48.82],  # 145.555
    [ 1, -2,  0,  0,  0,  0,    -0.32,    -0.86,     0.86,    -0.32],  # 145.755
    [ 1,  0,  0,  0, -2,  0,    -0.66,    -1.72,     1.72,    -0.66],  # 147.555
    [ 1, -1,  0, -2,  2, -2,    -0.42,    -0.92,     0.92,    -0.42],  # 153.655
    [ 1,  1,  0, -2,  0, -1,    -0.30,    -0.64,     0.64,    -0.30],  # 155.445
    [ 1,  1,  0, -2,  0, -2,    -1.61,    -3.46,     3.46,    -1.61],  # 155.455
    [ 1, -1,  0,  0,  0,  0,    -4.48,    -9.61,     9.61,    -4.48],  # 155.655
    [ 1, -1,  0,  0,  0, -1,    -0.90,    -1.93,     1.93,    -0.90],  # 155.665
    [ 1,  1,  0,  0, -2,  0,    -0.86,    -1.81,     1.81,    -0.86],  # 157.455
    [ 1,  0, -1, -2,  2, -2,     1.54,     3.03,    -3.03,     1.54],  # 162.556
    [ 1,  0,  0, -2,  2, -1,    -0.29,    -0.58,     0.58,    -0.29],  # 163.545
    [ 1,  0,  0, -2,  2, -2,    26.13,    51.25,   -51.25,    26.13],  # 163.555
    [ 1,  0,  1, -2,  2, -2,    -0.22,    -0.42,     0.42,    -0.22],  # 164.554
    [ 1,  0, -1,  0,  0,  0,    -0.61,    -1.20,     1.20,    -0.61],  # 164.556
    [ 1,  0,  0,  0,  0,  1,     1.54,     3.00,    -3.00,     1.54],  # 165.545
    [ 1,  0,  0,  0,  0,  0,   -77.48,  -151.74,   151.74,   -77.48],  # 165.555
    [ 1,  0,  0,  0,  0, -1,   -10.52,   -20.56,    20.56,   -10.52],  # 165.565
    [ 1,  0,  0,  0,  0, -2,     0.23,     0.44,    -0.44,     0.23],  # 165.575
    [ 1,  0,  1,  0,  0,  0,    -0.61,    -1.19,     1.19,    -0.61],  # 166.554
    [ 1,  0,  0,  2, -2,  2,    -1.09,    -2.11,     2.11,    -1.09],  # 167.555
    [ 1, -1,  0,  0,  2,  0,    -0.69,    -1.43,     1.43,    -0.69],  # 173.655
    [ 1,  1,  0,  0,  0,  0,    -3.46,    -7.28,     7.28,    -3.46],  # 175.455
    [ 1,  1,  0,  0,  0, -1,    -0.69,    -1.44,     1.44,    -0.69],  # 175.465
    [ 1,  0,  0,  0,  2,  0,    -0.37,    -1.06,     1.06,    -0.37],  # 183.555
    [ 1,  2,  0,  0,  0,  0,    -0.17,    -0.51,     0.51,    -0.17],  # 185.355
    [ 1,  0,  0,  2,  0,  2,    -1.10,    -3.42,     3.42,    -1.09],  # 185.555
    [ 1,  0,  0,  2,  0,  1,    -0.70,    -2.19,     2.19,    -0.70],  # 185.565
    [ 1,  0,  0,  2,  0,  0,    -0.15,    -0.46,     0.46,    -0.15],  # 185.575
    [ 1,  1,  0,  2,  0,  2,    -0.03,    -0.59,     0.59,    -0.03],  # 195.455
    [ 1,  1,  0,  2,  0,  1,    -0.02,    -0.38,     0.38,    -0.02],  # 195.465
    [ 2, -3,  0, -2,  0, -2,    -0.49,    -0.04,     0.63,     0.24],  # 225.855
    [ 2, -1,  0, -2, -2, -2,    -1.33,    -0.17,     1.53,     0.68],  # 227.655
    [ 2, -2,  0, -2,  0, -2,    -6.08,    -1.61,     3.13,     3.35],  # 235.755
    [ 2,  0,  0, -2, -2, -2,    -7.59,    -2.05,     3.44,     4.23],  # 237.555
    [ 2,  0,  1, -2, -2, -2,    -0.52,    -0.14,     0.22,     0.29],  # 238.554
    [ 2, -1, -1, -2,  0, -2,     0.47,     0.11,    -0.10,    -0.27],  # 244.656
    [ 2, -1,  0, -2,  0, -1,     2.12,     0.49,    -0.41,    -1.23],  # 245.645
    [ 2, -1,  0, -2,  0, -2,   -56.87,   -12.93,    11.15,    32.88],  # 245.655
    [ 2, -1,  1, -2,  0, -2,    -0.54,    -0.12,     0.10,     0.31],  # 246.654
    [ 2,  1,  0, -2, -2, -2,   -11.01,    -2.40,     1.89,     6.41],  # 247.455
    [ 2,  1,  1, -2, -2, -2,    -0.51,    -0.11,     0.08,     0.30],  # 248.454
    [ 2, -2,  0, -2,  2, -2,     0.98,     0.11,    -0.11,    -0.58],  # 253.755
    [ 2,  0, -1, -2,  0, -2,     1.13,     0.11,    -0.13,    -0.67],  # 254.556
    [ 2,  0,  0, -2,  0, -1,    12.32,     1.00,    -1.41,    -7.31],  # 255.545
    [ 2,  0,  0, -2,  0, -2,  -330.15,   -26.96,    37.58,   195.92],  # 255.555
    [ 2,  0,  1, -2,  0, -2,    -1.01,    -0.07,     0.11,     0.60],  # 256.554
    [ 2, -1,  0, -2,  2, -2,     2.47,    -0.28,    -0.44,    -1.48],  # 263.655
    [ 2,  1,  0, -2,  0, -2,     9.40,    -1.44,    -1.88,    -5.65],  # 265.455
    [ 2, -1,  0,  0,  0,  0,    -2.35,     0.37,     0.47,     1.41],  # 265.655
    [ 2, -1,  0,  0,  0, -1,    -1.04,     0.17,     0.21,     0.62],  # 265.665
    [ 2,  0, -1, -2,  2, -2,    -8.51,     3.50,     3.29,     5.11],  # 272.556
    [ 2,  0,  0, -2,  2, -2,  -144.13,    63.56,    59.23,    86.56],  # 273.555
    [ 2,  0,  1, -2,  2, -2,     1.19,    -0.56,    -0.52,    -0.72],  # 274.554
    [ 2,  0,  0,  0,  0,  1,     0.49,    -0.25,    -0.23,    -0.29],  # 275.545
    [ 2,  0,  0,  0,  0,  0,   -38.48,    19.14,    17.72,    23.11],  # 275.555
    [ 2,  0,  0,  0,  0, -1,   -11.44,     5.75,     5.32,     6.87],  # 275.565
    [ 2,  0,  0,  0,  0, -2,    -1.24,     0.63,     0.58,     0.75],  # 275.575
    [ 2,  1,  0,  0,  0,  0,    -1.77,     1.79,     1.71,     1.04],  # 285.455
    [ 2,  1,  0,  0,  0, -1,    -0.77,     0.78,     0.75,     0.45],  # 285.465
    [ 2,  0,  0,  2,  0,  2,    -0.33,     0.62,     0.65,     0.19],  # 295.555
])

_TAB_8_3 = np.array([
    [ 1, -1,  0, -2, -2, -2,    0.396,   -0.078],  # 117.655
    [ 1, -2,  0, -2,  0, -1,    0.195,   -0.059],  # 125.745
    [ 1, -2,  0, -2,  0, -2,    1.034,   -0.314],  # 125.755
    [ 1,  0,  0, -2, -2, -1,    0.224,   -0.073],  # 127.545
    [ 1,  0,  0, -2, -2, -2,    1.187,   -0.387],  # 127.555
    [ 1, -1,  0, -2,  0, -1,    0.966,   -0.474],  # 135.645
    [ 1, -1,  0, -2,  0, -2,    5.118,   -2.499],  # 135.655
    [ 1,  1,  0, -2, -2, -1,    0.172,   -0.090],  # 137.445
    [ 1,  1,  0, -2, -2, -2,    0.911,   -0.475],  # 137.455
    [ 1,  0,  0, -2,  0,  0,   -0.093,    0.070],  # 145.535
    [ 1,  0,  0, -2,  0, -1,    3.025,   -2.280],  # 145.545
    [ 1,  0,  0, -2,  0, -2,   16.020,  -12.069],  # 145.555
    [ 1, -2,  0,  0,  0,  0,   -0.103,    0.078],  # 145.755
    [ 1,  0,  0,  0, -2,  0,   -0.194,    0.154],  # 147.555
    [ 1, -1,  0, -2,  2, -2,   -0.083,    0.074],  # 153.655
    [ 1,  1,  0, -2,  0, -1,   -0.057,    0.050],  # 155.445
    [ 1,  1,  0, -2,  0, -2,   -0.308,    0.271],  # 155.455
    [ 1, -1,  0,  0,  0,  0,   -0.856,    0.751],  # 155.655
    [ 1, -1,  0,  0,  0, -1,   -0.172,    0.151],  # 155.665
    [ 1,  1,  0,  0, -2,  0,   -0.161,    0.137],  # 157.455
    [ 1,  0, -1, -2,  2, -2,    0.315,   -0.189],  # 162.556
    [ 1,  0,  0, -2,  2, -1,   -0.062,    0.035],  # 163.545
    [ 1,  0,  0, -2,  2, -2,    5.512,   -3.095],  # 163.555
    [ 1,  0,  1, -2,  2, -2,   -0.047,    0.025],  # 164.554
    [ 1,  0, -1,  0,  0,  0,   -0.134,    0.070],  # 164.556
    [ 1,  0,  0,  0,  0,  1,    0.348,   -0.171],  # 165.545
    [ 1,  0,  0,  0,  0,  0,  -17.620,    8.548],  # 165.555
    [ 1,  0,  0,  0,  0, -1,   -2.392,    1.159],  # 165.565
    [ 1,  0,  0,  0,  0, -2,    0.052,   -0.025],  # 165.575
    [ 1,  0,  1,  0,  0,  0,   -0.144,    0.065],  # 166.554
    [ 1,  0,  0,  2, -2,  2,   -0.267,    0.111],  # 167.555
    [ 1, -1,  0,  0,  2,  0,   -0.288,    0.043],  # 173.655
    [ 1,  1,  0,  0,  0,  0,   -1.610,    0.187],  # 175.455
    [ 1,  1,  0,  0,  0, -1,   -0.320,    0.037],  # 175.465
    [ 1,  0,  0,  0,  2,  0,   -0.407,   -0.005],  # 183.555
    [ 1,  2,  0,  0,  0,  0,   -0.213,   -0.005],  # 185.355
    [ 1,  0,  0,  2,  0,  2,   -1.436,   -0.037],  # 185.555
    [ 1,  0,  0,  2,  0,  1,   -0.921,   -0.023],  # 185.565
    [ 1,  0,  0,  2,  0,  0,   -0.193,   -0.005],  # 185.575
    [ 1,  1,  0,  2,  0,  2,   -0.396,   -0.024],  # 195.455
    [ 1,  1,  0,  2,  0,  1,   -0.253,   -0.015],  # 195.465
    [ 2, -3,  0, -2,  0, -2,   -0.089,   -0.011],  # 225.855
    [ 2, -1,  0, -2, -2, -2,   -0.224,   -0.032],  # 227.655
    [ 2, -2,  0, -2,  0, -2,   -0.637,   -0.177],  # 235.755
    [ 2,  0,  0, -2, -2, -2,   -0.745,   -0.222],  # 237.555
    [ 2,  0,  1, -2, -2, -2,   -0.049,   -0.015],  # 238.554
    [ 2, -1, -1, -2,  0, -2,    0.033,    0.013],  # 244.656
    [ 2, -1,  0, -2,  0, -1,    0.141,    0.058],  # 245.645
    [ 2, -1,  0, -2,  0, -2,   -3.795,   -1.556],  # 245.655
    [ 2, -1,  1, -2,  0, -2,   -0.035,   -0.015],  # 246.654
    [ 2,  1,  0, -2, -2, -2,   -0.698,   -0.298],  # 247.455
    [ 2,  1,  1, -2, -2, -2,   -0.032,   -0.014],  # 248.454
    [ 2, -2,  0, -2,  2, -2,    0.050,    0.022],  # 253.755
    [ 2,  0, -1, -2,  0, -2,    0.056,    0.025],  # 254.556
    [ 2,  0,  0, -2,  0, -1,    0.605,    0.266],  # 255.545
    [ 2,  0,  0, -2,  0, -2,  -16.195,   -7.140],  # 255.555
    [ 2,  0,  1, -2,  0, -2,   -0.049,   -0.021],  # 256.554
    [ 2, -1,  0, -2,  2, -2,    0.111,    0.034],  # 263.655
    [ 2,  1,  0, -2,  0, -2,    0.425,    0.117],  # 265.455
    [ 2, -1,  0,  0,  0,  0,   -0.106,   -0.029],  # 265.655
    [ 2, -1,  0,  0,  0, -1,   -0.047,   -0.013],  # 265.665
    [ 2,  0, -1, -2,  2, -2,   -0.437,   -0.019],  # 272.556
    [ 2,  0,  0, -2,  2, -2,   -7.547,   -0.159],  # 273.555
    [ 2,  0,  1, -2,  2, -2,    0.064,    0.000],  # 274.554
    [ 2,  0,  0,  0,  0,  1,    0.027,   -0.001],  # 275.545
    [ 2,  0,  0,  0,  0,  0,   -2.104,    0.041],  # 275.555
    [ 2,  0,  0,  0,  0, -1,   -0.627,    0.015],  # 275.565
    [ 2,  0,  0,  0,  0, -2,   -0.068,    0.002],  # 275.575
    [ 2,  1,  0,  0,  0,  0,   -0.146,    0.037],  # 285.455
    [ 2,  1,  0,  0,  0, -1,   -0.064,    0.017],  # 285.465
    [ 2,  0,  0,  2,  0,  2,   -0.049,    0.018],  # 295.555
])

_TAB_5_1A = np.array([
    [ 1, -1,  0, -2,  0, -1,     -0.4,      0.3,     -0.3,     -0.4],  # 135.645
    [ 1, -1,  0, -2,  0, -2,     -2.3,      1.3,     -1.3,     -2.3],  # 135.655
    [ 1,  1,  0, -2, -2, -2,     -0.4,      0.3,     -0.3,     -0.4],  # 137.455
    [ 1,  0,  0, -2,  0, -1,     -2.1,      1.2,     -1.2,     -2.1],  # 145.545
    [ 1,  0,  0, -2,  0, -2,    -11.4,      6.5,     -6.5,    -11.4],  # 145.555
    [ 1, -1,  0,  0,  0,  0,      0.8,     -0.5,      0.5,      0.8],  # 155.655
    [ 1,  0,  0, -2,  2, -2,     -4.8,      2.7,     -2.7,     -4.8],  # 163.555
    [ 1,  0,  0,  0,  0,  0,     14.3,     -8.2,      8.2,     14.3],  # 165.555
    [ 1,  0,  0,  0,  0, -1,      1.9,     -1.1,      1.1,      1.9],  # 165.565
    [ 1,  1,  0,  0,  0,  0,      0.8,     -0.4,      0.4,      0.8],  # 175.455
])

MICROARCSEC_TO_RAD = 1e-6 * ARCSEC_TO_RAD
_SUBDAILY_GRID_S = 300.0   # grid + 4-point Lagrange for many epochs: (ω h)^4 · 3/128 ≈ 1e-7 of ≤ 0.4 mas
_SUBDAILY_DIRECT_MAX = 2000
_LOD_STEP_S = 30.0


@dataclass(frozen=True)
class SubdailyEOP:
    """Sub-daily EOP variations at N epochs: radians for the pole, seconds for UT1 and LOD."""

    dxp_rad: np.ndarray
    dyp_rad: np.ndarray
    dut1_s: np.ndarray
    dlod_s: np.ndarray


def tidal_arguments(t_tt_s) -> np.ndarray:
    """(N, 6) arguments β = (γ = GMST + π, l, l', F, D, Ω) in radians at TT epochs (TN 36 eq. 5.43 for the
    Delaunay arguments, IAU 2006 GMST; both evaluated with TT, see the block comment above)."""
    import erfa

    t = np.atleast_1d(np.asarray(t_tt_s, dtype=float))
    jc = t / (ts.SECONDS_PER_DAY * 36525.0)
    d1, d2 = ts.jd_tt_two_part(t)
    gamma = erfa.gmst06(d1, d2, d1, d2) + np.pi
    return np.stack([gamma, erfa.fal03(jc), erfa.falp03(jc), erfa.faf03(jc), erfa.fad03(jc),
                     erfa.faom03(jc)], axis=1)


def _series(beta: np.ndarray, table: np.ndarray) -> list[np.ndarray]:
    theta = beta @ table[:, :6].T                        # (N, K)
    s, c = np.sin(theta), np.cos(theta)
    amp = table[:, 6:]
    return [s @ amp[:, 2 * i] + c @ amp[:, 2 * i + 1] for i in range(amp.shape[1] // 2)]


def _subdaily_direct(t: np.ndarray, libration: bool) -> np.ndarray:
    """(4, N): Δx_p, Δy_p [rad], ΔUT1 [s], ΔLOD [s] by direct summation of the tables."""
    beta = tidal_arguments(np.concatenate([t, t - _LOD_STEP_S, t + _LOD_STEP_S]))
    n = t.size
    x, y = _series(beta[:n], _TAB_8_2)
    if libration:
        xl, yl = _series(beta[:n], _TAB_5_1A)
        x, y = x + xl, y + yl
    (u,) = _series(beta, _TAB_8_3)
    dut1 = u[:n] * 1e-6
    dlod = -(u[2 * n:] - u[n:2 * n]) * 1e-6 / (2 * _LOD_STEP_S) * ts.SECONDS_PER_DAY
    return np.stack([x * MICROARCSEC_TO_RAD, y * MICROARCSEC_TO_RAD, dut1, dlod])


def subdaily_eop(t_tt_s, libration: bool = True) -> SubdailyEOP:
    """Ocean-tide (TN 36 Tables 8.2a/b, 8.3a/b) and libration (Table 5.1a) variations of the pole and
    UT1 at TT epochs (seconds since J2000), to add to the interpolated daily IERS values. Exact for few
    epochs; on a 300 s grid with 4-point Lagrange interpolation for many (error < 1e-7 relative)."""
    t = np.atleast_1d(np.asarray(t_tt_s, dtype=float))
    if t.size <= _SUBDAILY_DIRECT_MAX:
        v = _subdaily_direct(t, libration)
    else:
        g0 = np.floor(t.min() / _SUBDAILY_GRID_S) * _SUBDAILY_GRID_S - 2 * _SUBDAILY_GRID_S
        g1 = np.ceil(t.max() / _SUBDAILY_GRID_S) * _SUBDAILY_GRID_S + 2 * _SUBDAILY_GRID_S
        grid = np.arange(g0, g1 + 0.5 * _SUBDAILY_GRID_S, _SUBDAILY_GRID_S)
        vg = _subdaily_direct(grid, libration)
        v = np.stack([_lagrange4(grid, row, t) for row in vg])
    return SubdailyEOP(v[0], v[1], v[2], v[3])
