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
