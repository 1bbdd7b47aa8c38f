"""Time scales: UTC, TAI, TT, GPS, and the continuous epoch every computation uses.

Internal time is **TT seconds since J2000.0** (2000-01-01T12:00:00 TT), a float64 named ``*_tt_s``
everywhere (float64 resolves 0.12 us at 2026, under 1 mm of orbital motion). Calendar *labels* are
``numpy.datetime64[ns]`` arrays read in a named scale (``"UTC"``, ``"TAI"``, ``"TT"``, ``"GPS"``); a label
never travels without its scale. People see UTC as ISO 8601 with ``Z``.

Leap seconds come from ``Leap_Second.dat`` shipped by the maintained ``astropy-iers-data`` package
(IERS Bulletin C); the pre-1972 rubber-second offsets come from ERFA's ``dat`` (SOFA), which holds
the IERS table for those years. Nothing is typed in here.

Relations (IERS Conventions 2010, ch. 10): TT = TAI + 32.184 s; GPS = TAI - 19 s; TAI = UTC + dAT.
"""
from __future__ import annotations

import datetime as _dt
import functools
import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

import erfa
import numpy as np

TT_MINUS_TAI_S = 32.184
TAI_MINUS_GPS_S = 19.0
SCALES = ("UTC", "TAI", "TT", "GPS")
_J2000_LABEL = np.datetime64("2000-01-01T12:00:00", "ns")
_NS = 1_000_000_000
SECONDS_PER_DAY = 86400.0
MJD_J2000 = 51544.5


def _check_scale(scale: str) -> str:
    s = scale.upper()
    if s not in SCALES:
        raise ValueError(f"unknown time scale {scale!r}; valid: {', '.join(SCALES)}")
    return s


@dataclass(frozen=True)
class LeapSecondTable:
    """IERS leap-second table: ``mjd_utc[k]`` is the UTC day from which TAI-UTC = ``tai_minus_utc_s[k]``."""

    mjd_utc: np.ndarray
    tai_minus_utc_s: np.ndarray
    expires: _dt.date | None
    source: str
    sha256: str


def _iers_data_dir() -> Path:
    import astropy_iers_data

    return Path(astropy_iers_data.__file__).parent / "data"


@functools.lru_cache(maxsize=1)
def leap_second_table() -> LeapSecondTable:
    """Read ``Leap_Second.dat`` from astropy-iers-data (IERS Bulletin C format)."""
    path = _iers_data_dir() / "Leap_Second.dat"
    raw = path.read_bytes()
    mjd, dat, expires = [], [], None
    for line in raw.decode("ascii", "replace").splitlines():
        if line.startswith("#"):
            m = re.search(r"File expires on\s+(\d+)\s+(\w+)\s+(\d{4})", line)
            if m:
                expires = _dt.datetime.strptime(" ".join(m.groups()), "%d %B %Y").date()
            continue
        parts = line.split()
        if len(parts) == 5:
            mjd.append(float(parts[0]))
            dat.append(float(parts[4]))
    return LeapSecondTable(np.array(mjd), np.array(dat), expires, str(path), hashlib.sha256(raw).hexdigest())


def _labels_ns(labels) -> np.ndarray:
    a = np.asarray(labels)
    if a.dtype.kind != "M":
        a = a.astype("datetime64[ns]")
    return a.astype("datetime64[ns]")


def mjd_from_labels(labels) -> np.ndarray:
    """Modified Julian Date (float days) of calendar labels, in whatever scale the labels are."""
    ns = _labels_ns(labels).astype("int64")
    j2000_ns = _J2000_LABEL.astype("int64")
    return MJD_J2000 + (ns - j2000_ns) / (_NS * SECONDS_PER_DAY)


def tai_minus_utc_s(utc_labels) -> np.ndarray:
    """TAI-UTC in seconds at UTC labels (Bulletin C steps from 1972; ERFA ``dat`` before)."""
    mjd = np.atleast_1d(mjd_from_labels(utc_labels))
    tab = leap_second_table()
    idx = np.searchsorted(tab.mjd_utc, np.floor(mjd), side="right") - 1
    out = np.where(idx >= 0, tab.tai_minus_utc_s[np.clip(idx, 0, None)], np.nan)
    early = idx < 0
    if early.any():
        lab = _labels_ns(np.atleast_1d(utc_labels))[early]
        out[early] = [_erfa_dat(x) for x in lab]
    return out


def _erfa_dat(label: np.datetime64) -> float:
    d = label.astype("datetime64[us]").astype(_dt.datetime)
    frac = (d.hour * 3600 + d.minute * 60 + d.second + d.microsecond * 1e-6) / SECONDS_PER_DAY
    return float(erfa.dat(d.year, d.month, d.day, frac))


def labels_to_tt_s(labels, scale: str) -> np.ndarray:
    """Calendar labels read in ``scale`` → TT seconds since J2000.0 (float64 array)."""
    scale = _check_scale(scale)
    ns = _labels_ns(labels)
    base = (ns.astype("int64") - _J2000_LABEL.astype("int64")) / _NS
    if scale == "TT":
        return base
    if scale == "TAI":
        return base + TT_MINUS_TAI_S
    if scale == "GPS":
        return base + TAI_MINUS_GPS_S + TT_MINUS_TAI_S
    return base + tai_minus_utc_s(ns) + TT_MINUS_TAI_S


def tt_s_to_labels(t_tt_s, scale: str) -> np.ndarray:
    """TT seconds since J2000.0 → calendar labels (datetime64[ns]) in ``scale``.

    During an inserted leap second the UTC label repeats 23:59:59 (datetime64 has no :60)."""
    scale = _check_scale(scale)
    t = np.asarray(t_tt_s, dtype=float)
    offset = {"TT": 0.0, "TAI": TT_MINUS_TAI_S, "GPS": TT_MINUS_TAI_S + TAI_MINUS_GPS_S}.get(scale)
    if offset is not None:
        return _J2000_LABEL + np.round((t - offset) * _NS).astype("int64").astype("timedelta64[ns]")
    tai = t - TT_MINUS_TAI_S
    guess = _J2000_LABEL + np.round(tai * _NS).astype("int64").astype("timedelta64[ns]")
    for _ in range(2):
        dat = tai_minus_utc_s(guess)
        guess = _J2000_LABEL + np.round((tai - dat) * _NS).astype("int64").astype("timedelta64[ns]")
    return guess


def utc_to_tt_s(utc_labels) -> np.ndarray:
    return labels_to_tt_s(utc_labels, "UTC")


def tt_s_to_utc(t_tt_s) -> np.ndarray:
    return tt_s_to_labels(t_tt_s, "UTC")


def convert_labels(labels, from_scale: str, to_scale: str) -> np.ndarray:
    """Re-label calendar epochs from one scale to another (e.g. SP3 GPS labels → UTC)."""
    return tt_s_to_labels(labels_to_tt_s(labels, from_scale), to_scale)


def jd_tt_two_part(t_tt_s) -> tuple[np.ndarray, np.ndarray]:
    """Two-part Julian Date in TT, as ERFA wants: (2451545.0, days since J2000)."""
    t = np.asarray(t_tt_s, dtype=float)
    return np.full_like(t, 2451545.0), t / SECONDS_PER_DAY


_ISO_RE = re.compile(
    r"^\s*(\d{4})-(\d{2})-(\d{2})(?:[T ](\d{2}):(\d{2})(?::(\d{2}(?:\.\d*)?))?)?\s*(Z|UTC|\+00:00)?\s*$"
)
_DOY_RE = re.compile(r"^\s*(\d{4})-(\d{3})(?:T(\d{2}):(\d{2})(?::(\d{2}(?:\.\d*)?))?)?\s*(Z)?\s*$")


def parse_iso(text: str) -> np.datetime64:
    """Parse ``YYYY-MM-DD[THH:MM[:SS[.f]]][Z]`` or day-of-year ``YYYY-DDD[THH:MM:SS[.f]][Z]`` to a label.

    The scale is the caller's to name; ``Z`` is accepted and ignored. Seconds = 60 (a UTC leap
    second) is carried into the next minute. Raises ``ValueError`` naming the expected layouts."""
    m = _ISO_RE.match(text)
    if m:
        y, mo, d, hh, mm, ss = m.groups()[:6]
        base = np.datetime64(f"{y}-{mo}-{d}", "ns")
    else:
        m = _DOY_RE.match(text)
        if not m:
            raise ValueError(
                f"cannot read time {text!r}: expected YYYY-MM-DDTHH:MM:SS[.fff][Z] or YYYY-DDDTHH:MM:SS[.fff][Z]"
            )
        y, doy, hh, mm, ss = m.groups()[:5]
        if not 1 <= int(doy) <= 366:
            raise ValueError(f"day of year out of range in {text!r}")
        base = np.datetime64(f"{y}-01-01", "ns") + np.timedelta64(int(doy) - 1, "D")
    if hh is not None and (int(hh) > 23 or int(mm) > 59):
        raise ValueError(f"hour or minute out of range in {text!r}")
    secs = float(ss) if ss else 0.0
    if not 0.0 <= secs < 61.0:
        raise ValueError(f"seconds out of range in {text!r}")
    ns = (int(hh or 0) * 3600 + int(mm or 0) * 60) * _NS + int(round(secs * _NS))
    return base + np.timedelta64(ns, "ns")


def format_iso_utc(labels, digits: int = 6) -> list[str]:
    """UTC labels → ISO 8601 strings with ``Z`` and ``digits`` decimals of seconds."""
    out = []
    for s in np.datetime_as_string(np.atleast_1d(_labels_ns(labels)), unit="ns").tolist():   # one C call
        head, frac = s.split(".") if "." in s else (s, "0" * 9)
        out.append(f"{head}.{frac[:digits]}Z" if digits > 0 else f"{head}Z")
    return out


def utc_day_bounds_tt_s(date: str | _dt.date) -> tuple[float, float]:
    """[start, end) of a UTC calendar day in TT seconds since J2000.0."""
    d = np.datetime64(str(date), "D").astype("datetime64[ns]")
    t = utc_to_tt_s(np.array([d, d + np.timedelta64(1, "D")]))
    return float(t[0]), float(t[1])
