"""Earth gravity field: coefficient-file readers and spherical-harmonic acceleration.

Readers (pure functions on text, errors name the file and line):

- :func:`parse_gfc` — ICGEM ``.gfc`` (ICGEM format 2011): header keys ``earth_gravity_constant``,
  ``radius``, ``max_degree``, ``norm``, ``tide_system``, then ``gfc`` records ``n m C S [sigmaC sigmaS]``
  (order of records free: EGM2008 by degree, JGM3 by order then degree), Fortran ``D`` exponents
  (EGM2008's ``1.0d0``), stray header lines (JGM3's ``J2-DOT``) ignored, and the time-variable ICGEM 1.0
  records ``gfct`` (value at reference epoch t0 ``yyyymmdd``), ``trnd`` (per year), ``acos``/``asin``
  (period in years) evaluated at an epoch:
  ``G(t) = gfct + trnd (t-t0) + Σ acos_p cos(2π(t-t0)/p) + asin_p sin(2π(t-t0)/p)`` (EIGEN-6S header),
  with t - t0 in Julian years of 365.25 days (TT).
- :func:`parse_egm` — NGA EGM ASCII ``n m C S sigmaC sigmaS`` (no header; GM and radius given by caller,
  EGM96 defaults).

Coefficients are fully normalized (Heiskanen & Moritz 1967, eq. 1-73: P̄nm = sqrt((2-δm0)(2n+1)(n-m)!/(n+m)!) Pnm).

Acceleration: the Cunningham V/W recursion (Montenbruck & Gill 2000, *Satellite Orbits*, eqs. 3.29-3.33)
in its fully normalized form — the V̄nm/W̄nm recursion coefficients are the normalized-Legendre ones
(a_nm = sqrt((2n+1)(2n-1)/((n-m)(n+m))), b_nm = sqrt((2n+1)(n+m-1)(n-m-1)/((n-m)(n+m)(2n-3))),
sectorial sqrt((2m+1)/(2m))) and the acceleration sums carry the normalization ratios N_nm/N_{n+1,m±1}
in closed form, so nothing overflows at high degree and there is no pole singularity.
Input/output in the Earth-fixed frame (ITRF), metres and m/s². Two implementations:
:func:`accel_field_tab` (numba ``@njit``, one point, precomputed factors, used by the propagator) and
:func:`accel_field_numpy` (plain numpy, vectorized over N points, reference path).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path

import numpy as np
from numba import njit

__all__ = ["GravityField", "GravityFileError", "parse_gfc", "parse_egm", "load_gravity",
           "accel_field_one", "accel_field_tab", "field_tables", "accel_field_numpy", "accel_j2_numpy", "DEFAULT_MODEL"]

DEFAULT_MODEL = "EGM2008_20.gfc"
PACKAGED_MODELS = ("EGM2008_20.gfc",)
_JULIAN_YEAR_S = 365.25 * 86400.0
MAX_DEGREE = 2190   # EGM2008's full degree; a larger n in a file is refused (it would size the arrays)


class GravityFileError(ValueError):
    """A coefficient file that cannot be read: names file, line, reason and what was expected."""

    def __init__(self, file: str, line: int | None, reason: str, expected: str = ""):
        self.file, self.line, self.reason, self.expected = file, line, reason, expected
        where = f"{file}:{line}" if line else file
        msg = f"{where}: {reason}"
        if expected:
            msg += f" (expected {expected})"
        super().__init__(msg)


@dataclass(frozen=True)
class GravityField:
    """Fully normalized spherical-harmonic model. ``c[n, m]``, ``s[n, m]`` for 0 ≤ m ≤ n ≤ degree."""

    name: str
    mu_m3ps2: float
    re_m: float
    c: np.ndarray
    s: np.ndarray
    degree: int
    order: int
    tide_system: str = "unknown"
    header: str = ""

    @property
    def j2(self) -> float:
        """Unnormalized J2 = -C20 = -sqrt(5) C̄20."""
        return -math.sqrt(5.0) * float(self.c[2, 0])

    def truncated(self, degree: int, order: int | None = None) -> "GravityField":
        order = degree if order is None else order
        if degree > self.degree or order > degree:
            raise ValueError(f"{self.name}: cannot truncate degree {self.degree} model to {degree}x{order}")
        c = self.c[: degree + 1, : degree + 1].copy()
        s = self.s[: degree + 1, : degree + 1].copy()
        for m in range(order + 1, degree + 1):
            c[:, m] = 0.0
            s[:, m] = 0.0
        return replace(self, c=c, s=s, degree=degree, order=order)


_FLOAT = re.compile(r"[dD]")


def _num(tok: str, file: str, line: int, what: str) -> float:
    try:
        x = float(_FLOAT.sub("e", tok))
    except ValueError:
        raise GravityFileError(file, line, f"cannot read {what} {tok!r}", "a number such as 1.0e-06 or 1.0d0") from None
    if not math.isfinite(x):
        raise GravityFileError(file, line, f"{what} {tok!r} is not finite", "a finite number")
    return x


def _epoch_years(yyyymmdd: str, file: str, line: int) -> float:
    """Reference epoch yyyymmdd[.ffff] → Julian years since J2000.0 (TT, 12:00 taken as the day's origin 0h)."""
    m = re.fullmatch(r"(\d{4})(\d{2})(\d{2})(\.\d+)?", yyyymmdd)
    if not m:
        raise GravityFileError(file, line, f"bad reference epoch {yyyymmdd!r}", "yyyymmdd")
    y, mo, d = int(m.group(1)), int(m.group(2)), int(m.group(3))
    try:
        day = np.datetime64(f"{y:04d}-{mo:02d}-{d:02d}", "D")
    except ValueError:
        raise GravityFileError(file, line, f"bad reference epoch {yyyymmdd!r} (no such date)", "yyyymmdd") from None
    days = (day - np.datetime64("2000-01-01", "D")).astype(float) - 0.5 + float(m.group(4) or 0.0)
    return days * 86400.0 / _JULIAN_YEAR_S


def parse_gfc(text: str, name: str = "<gfc>", epoch_tt_s: float | None = None,
              max_degree: int | None = None) -> GravityField:
    """Read an ICGEM ``.gfc`` text. Time-variable terms are evaluated at ``epoch_tt_s`` (TT s since J2000;
    default J2000.0 — pass the propagation epoch). ``max_degree`` drops higher records while reading."""
    head: dict[str, str] = {}
    lines = text.splitlines()
    end = None
    for i, ln in enumerate(lines):
        if ln.strip().startswith("end_of_head"):
            end = i
            break
        parts = ln.split()
        if len(parts) >= 2:
            head.setdefault(parts[0].lower(), parts[1])
    if end is None:
        raise GravityFileError(name, None, "no end_of_head line", "an ICGEM .gfc header ending in end_of_head")
    for key in ("earth_gravity_constant", "radius"):
        if key not in head:
            raise GravityFileError(name, None, f"header key {key} missing", "ICGEM header keys earth_gravity_constant, radius")
    mu = _num(head["earth_gravity_constant"], name, 0, "earth_gravity_constant")
    re_m = _num(head["radius"], name, 0, "radius")
    if not (mu > 0.0 and re_m > 0.0):
        raise GravityFileError(name, None, f"earth_gravity_constant {mu} and radius {re_m} must be positive")
    norm = head.get("norm", "fully_normalized").lower()
    if norm != "fully_normalized":
        raise GravityFileError(name, None, f"norm {norm!r} not supported", "norm fully_normalized")
    try:
        nmax_head = int(head["max_degree"]) if "max_degree" in head else None
    except ValueError:
        raise GravityFileError(name, None, f"max_degree {head['max_degree']!r} not an integer") from None
    t_years = (epoch_tt_s or 0.0) / _JULIAN_YEAR_S
    recs: list[tuple[int, int, float, float]] = []
    t0_of: dict[tuple[int, int], float] = {}
    nmax = 0
    for k in range(end + 1, len(lines)):
        ln = lines[k]
        parts = ln.split()
        if not parts:
            continue
        key = parts[0].lower()
        lineno = k + 1
        if key not in ("gfc", "gfct", "trnd", "dot", "acos", "asin"):
            raise GravityFileError(name, lineno, f"unknown record key {parts[0]!r}", "gfc, gfct, trnd, acos or asin")
        if len(parts) < 5:
            raise GravityFileError(name, lineno, "too few fields", "key n m C S [sigmaC sigmaS] [t0|period]")
        try:
            n, m = int(parts[1]), int(parts[2])
        except ValueError:
            raise GravityFileError(name, lineno, "degree/order not integers", "integers n m") from None
        if not 0 <= m <= n:
            raise GravityFileError(name, lineno, f"order {m} outside 0..{n}", "0 <= m <= n")
        if n > MAX_DEGREE:
            raise GravityFileError(name, lineno, f"degree {n} above {MAX_DEGREE}", f"n <= {MAX_DEGREE}")
        if max_degree is not None and n > max_degree:
            continue
        c, s = _num(parts[3], name, lineno, "C"), _num(parts[4], name, lineno, "S")
        nmax = max(nmax, n)
        if key == "gfc":
            recs.append((n, m, c, s))
        elif key == "gfct":
            if len(parts) < 8:
                raise GravityFileError(name, lineno, "gfct without reference epoch", "gfct n m C S sC sS yyyymmdd")
            t0_of[(n, m)] = _epoch_years(parts[7], name, lineno)
            recs.append((n, m, c, s))
        elif key in ("trnd", "dot"):
            if (n, m) not in t0_of:
                raise GravityFileError(name, lineno, "trnd before its gfct", "a gfct record for this n m first")
            dt = t_years - t0_of[(n, m)]
            recs.append((n, m, c * dt, s * dt))
        else:
            if len(parts) < 8:
                raise GravityFileError(name, lineno, f"{key} without period", f"{key} n m C S sC sS period_years")
            if (n, m) not in t0_of:
                raise GravityFileError(name, lineno, f"{key} before its gfct", "a gfct record for this n m first")
            period = _num(parts[7], name, lineno, "period")
            if period == 0.0:
                raise GravityFileError(name, lineno, f"{key} with period 0", "a non-zero period in years")
            arg = 2.0 * math.pi * (t_years - t0_of[(n, m)]) / period
            f = math.cos(arg) if key == "acos" else math.sin(arg)
            recs.append((n, m, c * f, s * f))
    if not recs:
        raise GravityFileError(name, None, "no coefficient records", "gfc lines after end_of_head")
    if nmax_head is not None and max_degree is None and nmax != nmax_head:
        raise GravityFileError(name, None, f"records reach degree {nmax}, header says max_degree {nmax_head}",
                               "records up to max_degree")
    cc = np.zeros((nmax + 1, nmax + 1))
    ss = np.zeros((nmax + 1, nmax + 1))
    for n, m, c, s in recs:
        cc[n, m] += c
        ss[n, m] += s
    if not (np.isfinite(cc).all() and np.isfinite(ss).all()):  # finite terms whose time scaling overflows
        n, m = np.argwhere(~(np.isfinite(cc) & np.isfinite(ss)))[0]
        raise GravityFileError(name, None, f"coefficient n={n} m={m} not finite at the requested epoch",
                               "finite static + time-variable terms")
    return GravityField(name, mu, re_m, cc, ss, nmax, nmax, head.get("tide_system", "unknown"),
                        "\n".join(lines[: end + 1]))


def parse_egm(text: str, name: str = "<egm>", mu_m3ps2: float = 3.986004415e14,
              re_m: float = 6378136.3) -> GravityField:
    """Read the NGA EGM ASCII format (``n m C S sigmaC sigmaS``, no header). GM and radius are not in
    the file; defaults are EGM96's (Lemoine et al. 1998: 3.986004415e14 m³/s², 6378136.3 m)."""
    recs = []
    nmax = 0
    for k, ln in enumerate(text.splitlines(), start=1):
        parts = ln.split()
        if not parts:
            continue
        if len(parts) < 4:
            raise GravityFileError(name, k, "too few fields", "n m C S sigmaC sigmaS")
        try:
            n, m = int(parts[0]), int(parts[1])
        except ValueError:
            raise GravityFileError(name, k, "degree/order not integers", "n m C S sigmaC sigmaS") from None
        if not 0 <= m <= n:
            raise GravityFileError(name, k, f"order {m} outside 0..{n}", "0 <= m <= n")
        if n > MAX_DEGREE:
            raise GravityFileError(name, k, f"degree {n} above {MAX_DEGREE}", f"n <= {MAX_DEGREE}")
        recs.append((n, m, _num(parts[2], name, k, "C"), _num(parts[3], name, k, "S")))
        nmax = max(nmax, n)
    if not recs:
        raise GravityFileError(name, None, "no coefficient records", "lines n m C S sigmaC sigmaS")
    cc = np.zeros((nmax + 1, nmax + 1))
    ss = np.zeros((nmax + 1, nmax + 1))
    for n, m, c, s in recs:
        cc[n, m] = c
        ss[n, m] = s
    if cc[0, 0] == 0.0:
        cc[0, 0] = 1.0
    return GravityField(name, mu_m3ps2, re_m, cc, ss, nmax, nmax, "tide_free")


_CACHE: dict = {}      # (file, degree, order, epoch) -> field; the last _CACHE_MAX (a propagation's epoch is in the key)
_CACHE_MAX = 64


def load_gravity(file: str = DEFAULT_MODEL, degree: int | None = None, order: int | None = None,
                 epoch_tt_s: float | None = None) -> GravityField:
    """Load a model: ``file`` is a path, else a packaged name (ops/data: EGM2008_20.gfc). ``.gfc`` files
    are ICGEM, anything else the NGA EGM format. Truncated to ``degree`` x ``order`` (default: full)."""
    key = (file, degree, order, epoch_tt_s)
    if key in _CACHE:
        return _CACHE[key]
    p = Path(file)
    if p.is_file():
        text, name = p.read_text(encoding="latin-1"), str(p)
    else:
        try:
            res = resources.files("ops").joinpath("data", file)
            text, name = res.read_text(encoding="latin-1"), f"ops/data/{file}"
        except (FileNotFoundError, IsADirectoryError, OSError):
            raise ValueError(f"gravity model {file!r} is neither a file nor a packaged model "
                             f"({', '.join(PACKAGED_MODELS)})") from None
    if name.lower().endswith(".gfc") or "end_of_head" in text[:20000]:
        field = parse_gfc(text, name, epoch_tt_s)
    else:
        field = parse_egm(text, name)
    deg = field.degree if degree is None else int(degree)
    ordr = deg if order is None else int(order)
    if deg > field.degree:
        raise ValueError(f"{name}: degree {deg} asked, model has {field.degree}")
    field = field.truncated(deg, ordr)
    if len(_CACHE) >= _CACHE_MAX:          # a long backfill propagates at ever new epochs: keep it bounded
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = field
    return field


# ----------------------------------------------------------------------------------------------
# Acceleration: normalized Cunningham V/W recursion
# ----------------------------------------------------------------------------------------------

def field_tables(nmax: int) -> np.ndarray:
    """Precomputed recursion and acceleration factors for degree ``nmax`` (array (nmax+2, nmax+2, 5)):
    [..., 0] a_nm (sectorial sqrt((2m+1)/(2m)) on the diagonal, sqrt(2m+3) below it), [..., 1] b_nm,
    [..., 2] fp (m = 0: the x/y factor sqrt(½ q (n+1)(n+2))), [..., 3] fm, [..., 4] fz; q = (2n+1)/(2n+3)."""
    N = nmax + 2
    t = np.zeros((N, N, 5))
    for m in range(N):
        t[m, m, 0] = 0.0 if m == 0 else (math.sqrt(3.0) if m == 1 else math.sqrt((2.0 * m + 1.0) / (2.0 * m)))
        if m + 1 < N:
            t[m + 1, m, 0] = math.sqrt(2.0 * m + 3.0)
        for n in range(m + 2, N):
            t[n, m, 0] = math.sqrt((2.0 * n + 1.0) * (2.0 * n - 1.0) / ((n - m) * (n + m)))
            t[n, m, 1] = math.sqrt((2.0 * n + 1.0) * (n + m - 1.0) * (n - m - 1.0) / ((n - m) * (n + m) * (2.0 * n - 3.0)))
    for n in range(2, nmax + 1):
        q = (2.0 * n + 1.0) / (2.0 * n + 3.0)
        t[n, 0, 2] = math.sqrt(0.5 * q * (n + 1.0) * (n + 2.0))
        t[n, 0, 4] = math.sqrt(q) * (n + 1.0)
        for m in range(1, n + 1):
            t[n, m, 2] = math.sqrt(q * (n + m + 1.0) * (n + m + 2.0))
            t[n, m, 3] = math.sqrt((2.0 if m == 1 else 1.0) * q * (n - m + 2.0) * (n - m + 1.0))
            t[n, m, 4] = math.sqrt(q * (n + m + 1.0) * (n - m + 1.0))
    return t


@njit(cache=True)
def accel_field_tab(x, y, z, mu, re, c, s, nmax, mmax, tab, vw, out):
    """Acceleration [m/s²] at Earth-fixed (x, y, z) [m]: central term + degrees 2..nmax, orders ≤ mmax,
    with precomputed :func:`field_tables` ``tab`` and a work array ``vw`` (2, nmax+2, nmax+2)."""
    v = vw[0]
    w = vw[1]
    N = nmax + 1
    r2 = x * x + y * y + z * z
    rho = re * re / r2
    x0 = re * x / r2
    y0 = re * y / r2
    z0 = re * z / r2
    v[0, 0] = re / math.sqrt(r2)
    w[0, 0] = 0.0
    for m in range(min(N, mmax + 1) + 1):
        if m > 0:
            f = tab[m, m, 0]
            v[m, m] = f * (x0 * v[m - 1, m - 1] - y0 * w[m - 1, m - 1])
            w[m, m] = f * (x0 * w[m - 1, m - 1] + y0 * v[m - 1, m - 1])
        if m + 1 <= N:
            a = tab[m + 1, m, 0]
            v[m + 1, m] = a * z0 * v[m, m]
            w[m + 1, m] = a * z0 * w[m, m]
        for n in range(m + 2, N + 1):
            a = tab[n, m, 0]
            b = tab[n, m, 1] * rho
            v[n, m] = a * z0 * v[n - 1, m] - b * v[n - 2, m]
            w[n, m] = a * z0 * w[n - 1, m] - b * w[n - 2, m]
    ax = 0.0
    ay = 0.0
    az = 0.0
    for n in range(2, nmax + 1):
        cn = c[n, 0]
        f1 = tab[n, 0, 2]
        ax -= cn * f1 * v[n + 1, 1]
        ay -= cn * f1 * w[n + 1, 1]
        az -= cn * tab[n, 0, 4] * v[n + 1, 0]
        for m in range(1, min(n, mmax) + 1):
            cnm = c[n, m]
            snm = s[n, m]
            fp = tab[n, m, 2]
            fm = tab[n, m, 3]
            fz = tab[n, m, 4]
            ax += 0.5 * (-fp * (cnm * v[n + 1, m + 1] + snm * w[n + 1, m + 1])
                         + fm * (cnm * v[n + 1, m - 1] + snm * w[n + 1, m - 1]))
            ay += 0.5 * (fp * (-cnm * w[n + 1, m + 1] + snm * v[n + 1, m + 1])
                         + fm * (-cnm * w[n + 1, m - 1] + snm * v[n + 1, m - 1]))
            az += fz * (-cnm * v[n + 1, m] - snm * w[n + 1, m])
    g = mu / (re * re)
    r3 = r2 * math.sqrt(r2)
    out[0] = g * ax - mu * x / r3
    out[1] = g * ay - mu * y / r3
    out[2] = g * az - mu * z / r3


def accel_field_one(x, y, z, mu, re, c, s, nmax, mmax, out):
    """One point, convenience wrapper of :func:`accel_field_tab` (builds the tables each call)."""
    tab = field_tables(nmax)
    vw = np.zeros((2, nmax + 2, nmax + 2))
    accel_field_tab(float(x), float(y), float(z), float(mu), float(re), c, s, int(nmax), int(mmax), tab, vw, out)


def accel_field_numpy(r_itrf_m, field: GravityField, degree: int | None = None,
                      order: int | None = None) -> np.ndarray:
    """Plain-numpy reference path, vectorized over N points: same normalized V/W recursion.
    ``r_itrf_m`` (N,3) Earth-fixed [m] → (N,3) [m/s²] including the central term."""
    r = np.atleast_2d(np.asarray(r_itrf_m, dtype=float))
    nmax = field.degree if degree is None else degree
    mmax = nmax if order is None else order
    x, y, z = r[:, 0], r[:, 1], r[:, 2]
    re = field.re_m
    r2 = x * x + y * y + z * z
    rho = re * re / r2
    x0, y0, z0 = re * x / r2, re * y / r2, re * z / r2
    N = nmax + 1
    v = np.zeros((N + 1, N + 1, len(x)))
    w = np.zeros_like(v)
    v[0, 0] = re / np.sqrt(r2)
    for m in range(N + 1):
        if m > 0:
            f = np.sqrt(3.0) if m == 1 else np.sqrt((2.0 * m + 1.0) / (2.0 * m))
            v[m, m] = f * (x0 * v[m - 1, m - 1] - y0 * w[m - 1, m - 1])
            w[m, m] = f * (x0 * w[m - 1, m - 1] + y0 * v[m - 1, m - 1])
        if m + 1 <= N:
            a = np.sqrt(2.0 * m + 3.0)
            v[m + 1, m] = a * z0 * v[m, m]
            w[m + 1, m] = a * z0 * w[m, m]
        for n in range(m + 2, N + 1):
            a = np.sqrt((2.0 * n + 1.0) * (2.0 * n - 1.0) / ((n - m) * (n + m)))
            b = np.sqrt((2.0 * n + 1.0) * (n + m - 1.0) * (n - m - 1.0) / ((n - m) * (n + m) * (2.0 * n - 3.0)))
            v[n, m] = a * z0 * v[n - 1, m] - b * rho * v[n - 2, m]
            w[n, m] = a * z0 * w[n - 1, m] - b * rho * w[n - 2, m]
    ax = np.zeros_like(x)
    ay = np.zeros_like(x)
    az = np.zeros_like(x)
    c, s = field.c, field.s
    for n in range(2, nmax + 1):
        q = (2.0 * n + 1.0) / (2.0 * n + 3.0)
        f1 = np.sqrt(0.5 * q * (n + 1.0) * (n + 2.0))
        ax -= c[n, 0] * f1 * v[n + 1, 1]
        ay -= c[n, 0] * f1 * w[n + 1, 1]
        az -= c[n, 0] * (n + 1.0) * np.sqrt(q) * v[n + 1, 0]
        for m in range(1, min(n, mmax) + 1):
            fp = np.sqrt(q * (n + m + 1.0) * (n + m + 2.0))
            fm = np.sqrt((2.0 if m == 1 else 1.0) * q * (n - m + 2.0) * (n - m + 1.0))
            fz = np.sqrt(q * (n + m + 1.0) * (n - m + 1.0))
            cnm, snm = c[n, m], s[n, m]
            ax += 0.5 * (-fp * (cnm * v[n + 1, m + 1] + snm * w[n + 1, m + 1])
                         + fm * (cnm * v[n + 1, m - 1] + snm * w[n + 1, m - 1]))
            ay += 0.5 * (fp * (-cnm * w[n + 1, m + 1] + snm * v[n + 1, m + 1])
                         + fm * (-cnm * w[n + 1, m - 1] + snm * v[n + 1, m - 1]))
            az += fz * (-cnm * v[n + 1, m] - snm * w[n + 1, m])
    g = field.mu_m3ps2 / re ** 2
    r3 = r2 * np.sqrt(r2)
    mu = field.mu_m3ps2
    return np.stack([g * ax - mu * x / r3, g * ay - mu * y / r3, g * az - mu * z / r3], axis=1)


def accel_j2_numpy(r_m, mu_m3ps2: float, re_m: float, j2: float) -> np.ndarray:
    """Central + J2 acceleration in closed form (Vallado 2013, eq. 8-30), axis z = the body pole.
    (N,3) [m] → (N,3) [m/s²]."""
    r = np.atleast_2d(np.asarray(r_m, dtype=float))
    x, y, z = r[:, 0], r[:, 1], r[:, 2]
    rn = np.sqrt(x * x + y * y + z * z)
    k = -1.5 * j2 * mu_m3ps2 * re_m ** 2 / rn ** 5
    zz = 5.0 * z * z / (rn * rn)
    a0 = -mu_m3ps2 / rn ** 3
    return np.stack([a0 * x + k * x * (1 - zz), a0 * y + k * y * (1 - zz), a0 * z + k * z * (3 - zz)], axis=1)
