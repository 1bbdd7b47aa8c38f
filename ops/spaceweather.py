"""Space-weather provider for the density models: daily rows of the ``space_weather`` table → the
NRLMSISE-00 solar and geomagnetic inputs at an epoch. Pure computation, no I/O (loaders live in
``pipeline/spaceweather_io.py``).

NRLMSISE-00 input conventions (Picone et al. 2002, the model's Fortran header ``GTD7``; the same as
pymsis ``get_f107_ap``):

- ``F107``: daily F10.7 (observed, sfu) of the **previous** UT day;
- ``F107A``: 81-day average of F10.7 centred on the UT day (the table's ``f107_obs_ctr81_sfu``; computed
  here as the centred mean of the daily observed values when the source gives none, needing at least 54 of
  the 81 days);
- ``AP(1..7)``: (1) daily Ap of the UT day; (2) 3-hour ap of the interval containing the epoch; (3), (4),
  (5) ap of the intervals 3, 6, 9 h before; (6) mean of the eight 3-hour ap from 12 to 33 h before;
  (7) mean of the eight from 36 to 57 h before.

Rows are put on a dense daily grid from the first to the last row. Per day the best row is used:
``observed``/``interpolated`` first, then ``predicted_daily``, then ``predicted_monthly`` (ties: the row
issued last, then the later row of the table). Monthly predicted values (on the 1st of each month) are
linearly interpolated to daily values between the last daily row and the following months. Observed-period
gaps (e.g. DRAO's 12 missing days) of up to ``max_gap_days`` are filled by linear interpolation and marked
``interpolated``; longer gaps stay empty and a query touching them raises :class:`SpaceWeatherGapError`.
Each query reports the least certain status among the days it used (F10.7 previous day, the UT day, and
the ap history days), and ``used_status`` counts those, so a run can say what it relied on.
"""
from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

STATUS_ORDER = ("observed", "interpolated", "predicted_daily", "predicted_monthly")
_RANK = {s: i for i, s in enumerate(STATUS_ORDER)}
EXTRAPOLATED = "extrapolated"
CONSTANT = "constant"
_MISSING = -1
MJD_UNIX_EPOCH = 40587  # MJD of 1970-01-01


class SpaceWeatherError(ValueError):
    """A space-weather query cannot be answered from the series."""


class SpaceWeatherGapError(SpaceWeatherError):
    """The series has no value for a day a query needs."""


@dataclass(frozen=True)
class SpaceWeatherValues:
    """NRLMSISE-00 inputs at one epoch. ``ap_3h`` is the 7-element NRLMSISE-00 AP array (index 0 = daily
    Ap); ``status`` the least certain status among the days used."""

    f107_prev_day_sfu: float
    f107a_sfu: float
    ap_daily: float
    ap_3h: np.ndarray
    status: str


@dataclass
class SpaceWeatherSeries:
    """Dense daily series starting at ``mjd0`` (UTC MJD of day 0): observed F10.7 (sfu), 81-day centred
    F10.7 (sfu), daily Ap, the eight 3-hour ap per day (flattened, 8 per day) and a status code per day
    (index into ``STATUS_ORDER``, -1 where there is no value)."""

    mjd0: int
    f107_sfu: np.ndarray
    f107a_sfu: np.ndarray
    ap_daily: np.ndarray
    ap_3h: np.ndarray
    status_code: np.ndarray
    sources: tuple[str, ...] = ()
    is_constant: bool = False
    used_status: Counter = field(default_factory=Counter)
    _last: tuple | None = field(default=None, repr=False, compare=False)

    # ---- construction --------------------------------------------------------------------------
    @classmethod
    def constant(cls, f107_sfu: float, f107a_sfu: float, ap: float) -> "SpaceWeatherSeries":
        """Constant activity (mission config ``atmosphere.f107_sfu/f107a_sfu/ap``): every query returns
        these values with status ``constant`` and no date range limit."""
        one = np.array([float(f107_sfu)])
        return cls(mjd0=0, f107_sfu=one, f107a_sfu=np.array([float(f107a_sfu)]),
                   ap_daily=np.array([float(ap)]), ap_3h=np.full(8, float(ap)),
                   status_code=np.array([0], np.int8), sources=("constant",), is_constant=True)

    @classmethod
    def from_table(cls, table, source: str | None = None, *, max_gap_days: int = 7,
                   ap_fallback: float | None = None) -> "SpaceWeatherSeries":
        """Build from rows of the ``space_weather`` table (a ``pyarrow.Table`` or a dict of columns).

        ``source`` keeps only rows of that source. ``max_gap_days``: longest run of missing days bridged
        by linear interpolation of F10.7 (status ``interpolated``). ``ap_fallback``: Ap used for days that
        have F10.7 but no geomagnetic index (CelesTrak CSV ``PRM`` rows, DRAO, bridged gap days); default
        None leaves them empty so a query needing them raises :class:`SpaceWeatherGapError`.
        """
        cols = _columns(table)
        src = cols["source"]
        keep = np.arange(len(src)) if source is None else np.flatnonzero(src == source)
        if len(keep) == 0:
            raise SpaceWeatherError(f"no space_weather rows{'' if source is None else ' for source ' + source}")
        day = cols["mjd"][keep]
        rank = np.array([_RANK[s] for s in cols["status"][keep]], dtype=np.int64)
        iss = cols["issued"][keep]
        order = np.lexsort((-np.arange(len(keep)), -iss, rank, day))  # best row of each day first
        day, rank, keep = day[order], rank[order], keep[order]
        first = np.ones(len(day), bool)
        first[1:] = day[1:] != day[:-1]
        day, rank, keep = day[first], rank[first], keep[first]

        def get(name):
            return cols[name][keep].copy()

        f107, f107a, apd = get("f107_obs_sfu"), get("f107_obs_ctr81_sfu"), get("ap_daily")
        ap8 = np.stack([get(f"ap_3h_{j}") for j in range(1, 9)], axis=1)
        # a day with only the daily Ap (monthly predictions) uses it for its 3-hour values
        only_daily = np.isnan(ap8).all(axis=1) & ~np.isnan(apd)
        ap8[only_daily] = apd[only_daily, None]

        mjd0, mjd1 = int(day[0]), int(day[-1])
        nd = mjd1 - mjd0 + 1
        D_f107, D_f107a, D_apd = (np.full(nd, np.nan) for _ in range(3))
        D_ap8 = np.full((nd, 8), np.nan)
        D_st = np.full(nd, _MISSING, np.int8)
        idx = day - mjd0
        monthly = rank == _RANK["predicted_monthly"]
        daily = ~monthly
        D_f107[idx[daily]], D_f107a[idx[daily]], D_apd[idx[daily]] = f107[daily], f107a[daily], apd[daily]
        D_ap8[idx[daily]] = ap8[daily]
        D_st[idx[daily]] = rank[daily]
        # observed-period gaps: linear interpolation over short gaps
        _fill_gaps(D_f107, D_st, max_gap_days, _RANK["interpolated"])
        # 81-day centred mean where the source has none
        need = np.isnan(D_f107a) & (D_st >= 0)
        if need.any():
            D_f107a[need] = _centred_mean(D_f107, 81, 54)[need]
        # monthly predictions: interpolate from the last daily row through the monthly points
        if monthly.any():
            last_daily = int(idx[daily].max()) if daily.any() else -1
            m_idx = idx[monthly]
            m_idx_after = m_idx > last_daily
            m_idx, mf, mfa, mapd = (m_idx[m_idx_after], f107[monthly][m_idx_after],
                                    f107a[monthly][m_idx_after], apd[monthly][m_idx_after])
            if len(m_idx):
                if last_daily >= 0:
                    kx = np.concatenate([[last_daily], m_idx])
                    mf = np.concatenate([[D_f107[last_daily]], mf])
                    mfa = np.concatenate([[D_f107a[last_daily]], mfa])
                    mapd = np.concatenate([[D_apd[last_daily]], mapd])
                else:
                    kx = m_idx
                grid = np.arange(kx[0] + (1 if last_daily >= 0 else 0), kx[-1] + 1)
                D_f107[grid] = np.interp(grid, kx, mf)
                D_f107a[grid] = np.interp(grid, kx, mfa)
                ok = ~np.isnan(mapd)
                if ok.sum() >= 1:
                    D_apd[grid] = _interp_nan(grid, kx, mapd)
                    D_ap8[grid] = D_apd[grid, None]
                D_st[grid] = _RANK["predicted_monthly"]
        if ap_fallback is not None:  # days with F10.7 but no geomagnetic index (also bridged gap days)
            no_ap = np.isnan(D_apd) & (D_st >= 0)
            D_apd[no_ap] = ap_fallback
            D_ap8[no_ap & np.isnan(D_ap8).all(axis=1)] = ap_fallback
        srcs = tuple(sorted(set(src[keep].tolist())))
        return cls(mjd0=mjd0, f107_sfu=D_f107, f107a_sfu=D_f107a, ap_daily=D_apd,
                   ap_3h=D_ap8.reshape(-1), status_code=D_st, sources=srcs)

    # ---- coverage ------------------------------------------------------------------------------
    @property
    def first_mjd_utc(self) -> float:
        """First UTC MJD a full query is possible: the 3-hour interval 19 intervals (57 h) after the first
        one, i.e. day 2 of the series at 09:00 UT (the previous day's F10.7 exists from day 1)."""
        return -math.inf if self.is_constant else float(self.mjd0 + 2 + 3 / 8)

    @property
    def last_mjd_utc(self) -> float:
        """End (exclusive) of the last day of the series, UTC MJD."""
        return math.inf if self.is_constant else float(self.mjd0 + len(self.f107_sfu))

    def last_mjd_with_status(self, status: str) -> float | None:
        """End (exclusive, UTC MJD) of the last day with this status or a better one."""
        ok = np.flatnonzero((self.status_code >= 0) & (self.status_code <= _RANK[status]))
        return None if len(ok) == 0 else float(self.mjd0 + ok[-1] + 1)

    # ---- queries -------------------------------------------------------------------------------
    def at_mjd_utc(self, mjd_utc: float, allow_extrapolation: bool = False) -> SpaceWeatherValues:
        """NRLMSISE-00 inputs at a UTC MJD (module docstring). Past the last row raises
        :class:`SpaceWeatherError` unless ``allow_extrapolation`` (then the last day's values are held,
        status ``extrapolated``)."""
        if self.is_constant:
            self.used_status[CONSTANT] += 1
            a = float(self.ap_daily[0])
            return SpaceWeatherValues(float(self.f107_sfu[0]), float(self.f107a_sfu[0]), a,
                                      np.full(7, a), CONSTANT)
        mjd = float(mjd_utc)
        if not math.isfinite(mjd):
            raise SpaceWeatherError(f"epoch MJD {mjd_utc!r} is not finite")
        nd = len(self.f107_sfu)
        dayf = math.floor(mjd)
        i = dayf - self.mjd0
        k = i * 8 + min(int((mjd - dayf) * 8.0), 7)
        last = self._last
        if last is not None and last[0] == k and (k < nd * 8 or allow_extrapolation):
            self.used_status[last[1].status] += 1   # same 3-hour interval as the previous query
            return last[1]
        if k - 19 < 0 or i - 1 < 0:
            raise SpaceWeatherError(
                f"epoch MJD {mjd:.6f} UTC is before the space-weather series can answer (first full query "
                f"at MJD {self.first_mjd_utc:.3f}, {_mjd_to_iso(self.first_mjd_utc)} 09:00 UTC; needs the "
                "previous day and 57 h of ap history)")
        extrap = i >= nd
        if extrap:
            if not allow_extrapolation:
                raise SpaceWeatherError(
                    f"epoch MJD {mjd:.5f} UTC ({_mjd_to_iso(mjd)}) is past the last space-weather row "
                    f"({_mjd_to_iso(self.last_mjd_utc - 1)}); pass allow_extrapolation=True to hold the last "
                    "values, or ingest a newer file")
            i_last = nd - 1
            f107p = self.f107_sfu[min(i - 1, i_last)]
            f107a, apd = self.f107a_sfu[i_last], self.ap_daily[i_last]
            ap_last = self.ap_3h[nd * 8 - 1]
            hist = self.ap_3h[np.clip(np.arange(k - 19, k + 1), 0, nd * 8 - 1)]
            hist = np.where(np.arange(k - 19, k + 1) > nd * 8 - 1, ap_last, hist)
            days = np.array([i_last])
        else:
            f107p, f107a, apd = self.f107_sfu[i - 1], self.f107a_sfu[i], self.ap_daily[i]
            hist = self.ap_3h[k - 19:k + 1]          # hist[-1] is the current interval
            days = None
        h = hist.tolist()
        ap7 = np.array([apd, h[-1], h[-2], h[-3], h[-4], sum(h[-12:-4]) / 8.0, sum(h[-20:-12]) / 8.0])
        # days used: the ap history (from (k-19)//8, always before the F10.7 day i-1) through day i
        codes = self.status_code[days] if extrap else self.status_code[(k - 19) // 8:i + 1]
        apsum = apd + sum(h)
        if not (math.isfinite(f107p) and math.isfinite(f107a) and math.isfinite(apsum)) or codes.min() < 0:
            bad = [n for n, v in (("F10.7 (previous day)", f107p), ("F10.7 81-day average", f107a),
                                   ("Ap / 3-hour ap", apsum)) if not math.isfinite(v)]
            raise SpaceWeatherGapError(
                f"no {' , '.join(bad) or 'value'} in the space-weather series for the days before "
                f"{_mjd_to_iso(mjd)} (sources {', '.join(self.sources) or '?'}); the source may lack Ap "
                "(use ap_fallback or a CSSI/GFZ file) or have a gap longer than max_gap_days")
        status = EXTRAPOLATED if extrap else STATUS_ORDER[int(codes.max())]
        self.used_status[status] += 1
        ap7.setflags(write=False)
        out = SpaceWeatherValues(float(f107p), float(f107a), float(apd), ap7, status)
        self._last = (k, out)
        return out

    def at_mjd_utc_array(self, mjd_utc, allow_extrapolation: bool = False):
        """Vectorised :meth:`at_mjd_utc` (same values, rules and errors) for an array of UTC MJDs:
        returns ``(f107_prev_day_sfu[N], f107a_sfu[N], ap[N, 7], status list[N])``."""
        m = np.atleast_1d(np.asarray(mjd_utc, dtype=float))
        n = len(m)
        if self.is_constant:
            self.used_status[CONSTANT] += n
            a = float(self.ap_daily[0])
            return (np.full(n, float(self.f107_sfu[0])), np.full(n, float(self.f107a_sfu[0])),
                    np.full((n, 7), a), [CONSTANT] * n)
        if n == 0:
            return np.empty(0), np.empty(0), np.empty((0, 7)), []
        if not np.isfinite(m).all():
            raise SpaceWeatherError(f"epoch MJD {m[~np.isfinite(m)][0]!r} is not finite")
        nd = len(self.f107_sfu)
        dayf = np.floor(m)
        i = dayf.astype(np.int64) - self.mjd0
        k = i * 8 + np.minimum(((m - dayf) * 8.0).astype(np.int64), 7)
        early = (k - 19 < 0) | (i - 1 < 0)
        if early.any():
            self.at_mjd_utc(float(m[early][0]))           # raises the scalar message
        extrap = i >= nd
        if extrap.any() and not allow_extrapolation:
            self.at_mjd_utc(float(m[extrap][0]))           # raises the scalar message
        ip, ii = np.minimum(i - 1, nd - 1), np.minimum(i, nd - 1)
        f107p, f107a, apd = self.f107_sfu[ip], self.f107a_sfu[ii], self.ap_daily[ii]
        hist = self.ap_3h[np.minimum(k[:, None] + np.arange(-19, 1)[None, :], nd * 8 - 1)]
        ap = np.column_stack([apd, hist[:, -1], hist[:, -2], hist[:, -3], hist[:, -4],
                              hist[:, -12:-4].sum(axis=1) / 8.0, hist[:, -20:-12].sum(axis=1) / 8.0])
        d0 = (k - 19) // 8
        dd = d0[:, None] + np.arange(4)[None, :]                # d0 >= i - 3 always
        use = dd <= i[:, None]
        codes = np.where(use, self.status_code[np.minimum(dd, nd - 1)], -9)
        cmax = codes.max(axis=1)
        cmin = np.where(use, codes, 99).min(axis=1)
        cmax = np.where(extrap, self.status_code[nd - 1], cmax)
        cmin = np.where(extrap, self.status_code[nd - 1], cmin)
        bad = (cmin < 0) | ~np.isfinite(f107p) | ~np.isfinite(f107a) | ~np.isfinite(hist.sum(axis=1) + apd)
        if bad.any():
            self._last = None
            self.at_mjd_utc(float(m[bad][0]), allow_extrapolation)  # raises the scalar message
            raise SpaceWeatherGapError(f"no space-weather value for MJD {float(m[bad][0]):.5f} UTC")
        status = [EXTRAPOLATED if e else STATUS_ORDER[c] for e, c in zip(extrap.tolist(), cmax.tolist())]
        self.used_status.update(status)
        return f107p.astype(float), f107a.astype(float), ap, status

    def status_note(self) -> str:
        """One line for a run's message: how many queries used which status."""
        if not self.used_status:
            return "space weather: no queries"
        parts = ", ".join(f"{s} {n}" for s, n in sorted(self.used_status.items(),
                                                          key=lambda kv: _RANK.get(kv[0], 9)))
        return f"space weather ({', '.join(self.sources)}): {parts}"


# ---- helpers ----------------------------------------------------------------------------------------
_NUM_COLS = ("f107_obs_sfu", "f107_obs_ctr81_sfu", "ap_daily", *[f"ap_3h_{j}" for j in range(1, 9)])


def _columns(table) -> dict:
    """The columns from_table needs as numpy arrays (nulls → NaN): a pyarrow Table or a dict of lists."""
    out = {}
    if hasattr(table, "column_names"):
        import pyarrow as pa
        import pyarrow.compute as pc

        names = table.column_names

        def col(n):
            return table.column(n) if n in names else None

        n = table.num_rows
        d = col("date_utc").cast(pa.date32()).cast(pa.int32())
        out["mjd"] = d.to_numpy(zero_copy_only=False).astype(np.int64) + MJD_UNIX_EPOCH
        out["source"] = np.array(col("source").to_pylist() if col("source") is not None else [""] * n, object)
        out["status"] = np.array(col("status").to_pylist(), object)
        iss = col("issued_utc")
        out["issued"] = (np.zeros(n) if iss is None else pc.fill_null(
            iss.cast(pa.timestamp("ns", tz="UTC")).cast(pa.int64()), 0).to_numpy(zero_copy_only=False) / 1e9)
        for name in _NUM_COLS:
            c = col(name)
            out[name] = (np.full(n, np.nan) if c is None else
                         pc.fill_null(c.cast(pa.float64()), np.nan).to_numpy(zero_copy_only=False).astype(float))
        return out
    t = dict(table)
    n = len(t["date_utc"])
    out["mjd"] = np.array([_to_mjd(x) for x in t["date_utc"]], np.int64)
    out["source"] = np.array(t.get("source", [""] * n), object)
    out["status"] = np.array(t["status"], object)
    out["issued"] = np.array([_issued_key(x) for x in t.get("issued_utc", [None] * n)], float)
    for name in _NUM_COLS:
        c = t.get(name)
        out[name] = np.full(n, np.nan) if c is None else np.array([np.nan if x is None else float(x) for x in c])
    return out


def _to_mjd(d) -> int:
    if hasattr(d, "toordinal"):
        return d.toordinal() - 678576  # date.toordinal(1858-11-17) = 678576
    return int(np.datetime64(d, "D").astype(np.int64)) + MJD_UNIX_EPOCH


def _issued_key(x) -> float:
    if x is None:
        return 0.0
    if hasattr(x, "timestamp"):
        return x.timestamp()
    return float(np.datetime64(x, "s").astype(np.int64))


def _mjd_to_iso(mjd: float) -> str:
    if not math.isfinite(mjd):
        return str(mjd)
    return str(np.datetime64(int(math.floor(mjd)) - MJD_UNIX_EPOCH, "D"))


def _fill_gaps(v: np.ndarray, st: np.ndarray, max_gap: int, code: int) -> None:
    """Linear interpolation over runs of missing days (status -1) no longer than ``max_gap``, in place."""
    miss = st < 0
    if not miss.any():
        return
    good = np.flatnonzero(~miss & np.isfinite(v))
    for a, b in zip(good[:-1], good[1:]):
        if 1 < b - a <= max_gap + 1:
            j = np.arange(a + 1, b)
            v[j] = v[a] + (v[b] - v[a]) * (j - a) / (b - a)
            st[j] = code


def _centred_mean(v: np.ndarray, width: int, min_count: int) -> np.ndarray:
    ok = np.isfinite(v)
    x = np.where(ok, v, 0.0)
    k = np.ones(width)
    s = np.convolve(x, k, mode="same")
    c = np.convolve(ok.astype(float), k, mode="same")
    out = np.full(len(v), np.nan)
    good = c >= min_count
    out[good] = s[good] / c[good]
    return out


def _interp_nan(grid, kx, ky):
    """Linear interpolation; a grid day whose bracketing points include a missing value is NaN."""
    ok = ~np.isnan(ky)
    if ok.all():
        return np.interp(grid, kx, ky)
    out = np.interp(grid, kx[ok], ky[ok]) if ok.any() else np.full(len(grid), np.nan)
    j = np.clip(np.searchsorted(kx, grid), 0, len(kx) - 1)
    jl = np.clip(j - 1, 0, len(kx) - 1)
    exact = kx[j] == grid
    bad = np.where(exact, ~ok[j], ~ok[j] | ~ok[jl])
    out[bad] = np.nan
    return out
