"""Repeat-orbit design for a Sun-synchronous repeat ground track (TMLA 1992, section 2, eqs. 1-4).

Units: SI (m, s, rad) in arguments unless the name says otherwise; longitudes in degrees.

- Eq. 1 / 1a (TMLA): ``Mod(R·|DL|, 360) = 360 − S/Rₑ·180/π`` (eastward-advancing) or ``S/Rₑ·180/π``
  (westward-advancing), i.e. ``DL = (360·k ∓ S/Rₑ·180/π)/R`` for the integer number of nodal days k
  (seed_tables.md, Table 5 note). ``Rₑ = 6378.14 km`` (TMLA eq. 3) for the spacing geometry.
- Eq. 2 (TMLA): ``DL = (ωₑ − Ω̇)·P`` — longitude interval between successive ascending nodes. Here P is
  the J2 *nodal* period (better than the Keplerian period of eq. 2, as Lee et al. eq. 2 asks) and Ω̇ the
  first-order J2 node rate (TMLA eq. 7, Vallado 4th ed. eq. 9-41); for a Sun-synchronous orbit Ω̇ is the
  mean motion of the mean Sun, 360°/tropical year.
- Eq. 4 (TMLA): ``N_min = π·Rₑ/(W − DS)`` orbits (two equator crossings per orbit: 2·π·Rₑ/S crossings).

The J2 secular rates, nodal period and DLONG are those of ``ops.elements``/``ops.meanmodel``, called
with this module's constants (EGM2008 GM, J2 and reference radius; the IERS conventional ωₑ rounded as
TMLA uses it), which the design and the PC simulation (``ops.tmla_sim``) share.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, asdict

import numpy as np
from scipy.optimize import brentq

from ops import elements, meanmodel

MU_M3PS2 = 3.986004418e14          # EGM2008 / WGS84 GM
RE_GRAV_M = 6378136.3              # EGM2008 reference radius (J2 scaling)
J2 = 1.0826266835531513e-3         # EGM2008 tide-free: -C20·√5, C20 = -4.84165143790815e-4
OMEGA_EARTH_RADPS = 7.292115e-5    # IERS conventional Earth rotation rate
RE_TMLA_M = 6378140.0              # TMLA eq. 3 spherical Earth radius (spacing and altitude)
TROPICAL_YEAR_S = 365.2421897 * 86400.0
SUN_SYNC_RATE_RADPS = 2.0 * math.pi / TROPICAL_YEAR_S   # mean-Sun right-ascension rate


def mean_motion_radps(a_m):
    return np.sqrt(MU_M3PS2 / np.asarray(a_m, dtype=float) ** 3)


def node_rate_radps(a_m, e, i_rad):
    """First-order J2 secular node rate Ω̇ = −3/2·n·J2·(R/p)²·cos i (TMLA eq. 7; Vallado eq. 9-41), rad/s,
    from :func:`ops.elements.j2_secular_rates` with this module's constants."""
    return elements.j2_secular_rates(a_m, e, i_rad, MU_M3PS2, J2, RE_GRAV_M)[0]


def nodal_period_s(a_m, e, i_rad):
    """J2 nodal (draconic) period 2π/(Ṁ + ω̇), s, from the first-order secular rates (Vallado eq. 9-41;
    :func:`ops.elements.nodal_period_s`), a the mean SMA."""
    return elements.nodal_period_s(a_m, e, i_rad, MU_M3PS2, J2, RE_GRAV_M)


def sun_sync_inclination_rad(a_m, e=0.0):
    """Inclination making Ω̇ (TMLA eq. 7) equal the mean-Sun rate, rad (mean elements;
    :func:`ops.elements.sun_synchronous_inclination_rad` with this module's constants)."""
    with np.errstate(invalid="ignore"):
        i = elements.sun_synchronous_inclination_rad(a_m, e, MU_M3PS2, J2, RE_GRAV_M)
    if np.any(np.isnan(i)):
        raise ValueError("no Sun-synchronous inclination at this semi-major axis")
    return i


def dlong_deg(a_m, e=0.0, i_rad=None):
    """TMLA eq. 2: DL = (ωₑ − Ω̇)·P_nodal, deg — westward longitude step between successive ascending
    nodes (:func:`ops.meanmodel.dlong_deg` with this module's constants). ``i_rad=None`` takes the
    Sun-synchronous inclination for ``a_m``."""
    if i_rad is None:
        i_rad = sun_sync_inclination_rad(a_m, e)
    return meanmodel.dlong_deg(a_m, i_rad, e, MU_M3PS2, J2, RE_GRAV_M, OMEGA_EARTH_RADPS)


def dlong_sensitivity_deg_per_m(a_m, e=0.0, i_rad=None):
    """dDL/da, deg/m, with Ω̇ held at its value (TMLA: "a in eq. 7 is assumed constant"):
    (ωₑ − Ω̇)·dP/da = (ωₑ − Ω̇)·3P/(2a). TMLA eq. 6 as printed, (180/π)(ωₑ − Ω̇)P, lacks the factor
    3/(2a) of dP/da; with it the units come out as printed (deg per length)."""
    if i_rad is None:
        i_rad = sun_sync_inclination_rad(a_m, e)
    a = np.asarray(a_m, dtype=float)
    return np.degrees((OMEGA_EARTH_RADPS - node_rate_radps(a, e, i_rad)) * 1.5 * nodal_period_s(a, e, i_rad) / a)


def sma_for_dlong_m(dl_deg: float, e: float = 0.0, i_rad: float | None = None) -> float:
    """Mean SMA (m) whose DL (TMLA eq. 2, J2 nodal period) equals ``dl_deg``; Sun-synchronous if
    ``i_rad`` is None. Solved by Brent's method to 1e-6 m."""
    def f(a):
        return float(dlong_deg(a, e, i_rad)) - dl_deg
    return brentq(f, RE_GRAV_M + 80e3, RE_GRAV_M + 4000e3, xtol=1e-6, rtol=1e-15)


def dlong_for_repeat_deg(revs: int, days: int, spacing_m: float, direction: str) -> float:
    """TMLA eqs. 1/1a solved for DL: (360·k − s)/R eastward, (360·k + s)/R westward, s = S/Rₑ·180/π."""
    s_deg = math.degrees(spacing_m / RE_TMLA_M)
    if direction == "eastward":
        return (360.0 * days - s_deg) / revs
    if direction == "westward":
        return (360.0 * days + s_deg) / revs
    raise ValueError(f"direction must be eastward or westward, got {direction!r}")


def n_min_orbits(spacing_m: float) -> int:
    """TMLA eq. 4: N_min = π·Rₑ/S orbits, rounded up to a whole orbit (3579 for 5.6 km, 3455 for 5.8 km)."""
    return int(math.ceil(math.pi * RE_TMLA_M / spacing_m - 1e-9))


def n_min_crossings(spacing_m: float) -> int:
    """Equator crossings (ascending + descending) to tile the equator: 2·π·Rₑ/S, rounded up (7157, 6910)."""
    return int(math.ceil(2.0 * math.pi * RE_TMLA_M / spacing_m - 1e-9))


def ideal_node_longitudes_deg(dl_deg: float, n_crossings: int, lon0_deg: float = 0.0) -> np.ndarray:
    """Equator-crossing longitudes of the unperturbed circular orbit: ascending λⱼ = λ₀ − j·DL, the
    descending node half a nodal period later at λⱼ + 180° − DL/2; interleaved asc, desc, asc, ...;
    wrapped to [-180, 180)."""
    j = np.arange((n_crossings + 1) // 2, dtype=float)
    asc = lon0_deg - j * dl_deg
    desc = asc + 180.0 - dl_deg / 2.0
    lon = np.empty(2 * j.size)
    lon[0::2] = asc
    lon[1::2] = desc
    return (lon[:n_crossings] + 180.0) % 360.0 - 180.0


@dataclass
class RepeatCandidate:
    revs: int
    days: int
    direction: str
    dlong_deg: float
    spacing_km: float
    mean_sma_m: float
    altitude_km: float
    inclination_deg: float
    nodal_period_s: float
    n_min_orbits: int
    n_min_crossings: int
    cycle_days: float
    ideal_coverage_percent: float
    efficiency: float

    def as_dict(self) -> dict:
        return asdict(self)


def design_repeat(swath_m: float, overlap_m: float, alt_range_m: tuple[float, float],
                  revs_range: tuple[int, int], e: float = 0.0, with_coverage: bool = True) -> list[RepeatCandidate]:
    """All repeat candidates of TMLA eqs. 1-4: for each R in ``revs_range`` (inclusive), each direction
    and each whole number of nodal days k coprime with R whose DL puts the mean altitude (a − Rₑ,
    TMLA eq. 3) inside ``alt_range_m``: DL, mean SMA, Sun-synchronous inclination, N_min.
    The efficiency figure is the ideal (unperturbed, circular) equator coverage after N_min crossings
    with the swath width, divided by 100 (1.0 = N_min suffices, TMLA section 2 "efficient")."""
    from ops.coverage import equator_coverage   # local: coverage is the consumer of this module's tracks

    spacing_m = swath_m - overlap_m
    if spacing_m <= 0:
        raise ValueError("overlap must be smaller than the swath")
    a_lo, a_hi = RE_TMLA_M + alt_range_m[0], RE_TMLA_M + alt_range_m[1]
    dl_lo, dl_hi = float(dlong_deg(a_lo, e)), float(dlong_deg(a_hi, e))
    s_deg = math.degrees(spacing_m / RE_TMLA_M)
    nmo, nmc = n_min_orbits(spacing_m), n_min_crossings(spacing_m)
    out: list[RepeatCandidate] = []
    for revs in range(int(revs_range[0]), int(revs_range[1]) + 1):
        for direction, sgn in (("eastward", -1.0), ("westward", 1.0)):
            k_lo = math.ceil((revs * dl_lo - sgn * s_deg) / 360.0)
            k_hi = math.floor((revs * dl_hi - sgn * s_deg) / 360.0)
            for k in range(max(k_lo, 1), k_hi + 1):
                if math.gcd(k, revs) != 1:
                    continue
                dl = dlong_for_repeat_deg(revs, k, spacing_m, direction)
                a = sma_for_dlong_m(dl, e)
                inc = float(sun_sync_inclination_rad(a, e))
                pn = float(nodal_period_s(a, e, inc))
                cov = float("nan")
                if with_coverage:
                    cov = equator_coverage(ideal_node_longitudes_deg(dl, nmc), swath_m,
                                           radius_m=RE_TMLA_M).coverage_percent
                out.append(RepeatCandidate(
                    revs=revs, days=k, direction=direction, dlong_deg=dl, spacing_km=spacing_m / 1e3,
                    mean_sma_m=a, altitude_km=(a - RE_TMLA_M) / 1e3, inclination_deg=math.degrees(inc),
                    nodal_period_s=pn, n_min_orbits=nmo, n_min_crossings=nmc, cycle_days=nmo * pn / 86400.0,
                    ideal_coverage_percent=cov, efficiency=cov / 100.0))
    return out
