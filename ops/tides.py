"""Solid Earth tides: the IERS 2010 step-1 degree-2 corrections to the geopotential (IERS Conventions
2010, ch. 6.2, eq. 6.6) from the Sun and the Moon, and the acceleration they cause.

Eq. 6.6 (n = 2, m = 0, 1, 2), fully normalized coefficients::

    ΔC̄2m − i ΔS̄2m = k2m / 5 · Σ_j (GM_j / GM⊕) (R⊕ / r_j)³ P̄2m(sin Φ_j) e^(−i m λ_j)

with Φ_j, λ_j the body-fixed (ITRF) latitude and longitude of body j and the anelastic Love numbers
of Table 6.3: k20 = 0.30190, k21 = 0.29830 − 0.00144 i, k22 = 0.30102 − 0.00130 i. In Cartesian form
(ŝ = (x̂, ŷ, ẑ) the unit vector to the body in ITRF, f_j = (GM_j/GM⊕)(R⊕/r_j)³) the *unnormalized*
corrections are (C_2m = N_2m C̄_2m, N_20 = √5, N_21 = √(5/3), N_22 = √(5/12))::

    ΔC20 = k20 Σ f (3ẑ² − 1)/2
    ΔC21 − i ΔS21 = k21 Σ f ẑ (x̂ − i ŷ)
    ΔC22 − i ΔS22 = k22/4 · Σ f (x̂ − i ŷ)²

and the degree-2 potential V = GM⊕ R⊕² xᵀ M x / r⁵ with the traceless symmetric
M = [[−C20/2 + 3C22, 3S22, 3C21/2], [3S22, −C20/2 − 3C22, 3S21/2], [3C21/2, 3S21/2, C20]], so
a = ∇V = GM⊕ R⊕² (2 M x / r⁵ − 5 (xᵀ M x) x / r⁷) (ITRF).

Not included: the degree-3 terms of eq. 6.6 (k3m ≈ 0.093; the Moon's contribution is ~R⊕/r☾ ≈ 1/60
of degree 2 times k3/k2 ≈ 0.3, ~0.5 %), the degree-4 k⁽⁺⁾ terms of eq. 6.7 (~0.3 %), the step-2
frequency-dependent corrections (Table 6.5a-c, up to ~10 % of ΔC21 through K1) and the pole tide.
For a tide-free gravity field (EGM2008) the whole of eq. 6.6 applies; for a zero-tide field the
permanent part ⟨ΔC̄20⟩ = A0 H0 k20 = 4.4228e-8 · (−0.31460) · k20 (eq. 6.13) is removed.
Reference in tests: Orekit's ``SolidTidesField`` with IERS 2010 Love numbers, step 1 only
(tests/test_srp_tides_orekit.py).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["K20", "K21_RE", "K21_IM", "K22_RE", "K22_IM", "permanent_dc20_norm", "delta_c2",
           "tide_accel_itrf", "tide_acceleration_itrf"]

K20 = 0.30190
K21_RE, K21_IM = 0.29830, -0.00144
K22_RE, K22_IM = 0.30102, -0.00130
TIDE_SYSTEMS = ("tide_free", "zero_tide")


def permanent_dc20_norm(k20: float = K20) -> float:
    """⟨ΔC̄20⟩ = A0 H0 k20 (IERS 2010 eq. 6.13, normalized), to remove for a zero-tide field."""
    return 4.4228e-8 * (-0.31460) * k20


@njit(cache=True)
def delta_c2(sun_itrf, moon_itrf, gm_m3ps2, re_m, gm_sun, gm_moon, out):
    """Unnormalized ΔC20, ΔC21, ΔS21, ΔC22, ΔS22 (out (5,)) of eq. 6.6 from the Sun and Moon ITRF
    positions [m] (3,)."""
    for k in range(5):
        out[k] = 0.0
    for j in range(2):
        if j == 0:
            bx, by, bz, gm = sun_itrf[0], sun_itrf[1], sun_itrf[2], gm_sun
        else:
            bx, by, bz, gm = moon_itrf[0], moon_itrf[1], moon_itrf[2], gm_moon
        rb = math.sqrt(bx * bx + by * by + bz * bz)
        q = re_m / rb
        f = gm / gm_m3ps2 * q * q * q
        x = bx / rb
        y = by / rb
        z = bz / rb
        out[0] += K20 * f * (3.0 * z * z - 1.0) * 0.5
        a1 = f * z * x
        b1 = f * z * y
        out[1] += K21_RE * a1 + K21_IM * b1
        out[2] += K21_RE * b1 - K21_IM * a1
        a2 = f * (x * x - y * y) * 0.25
        b2 = f * 2.0 * x * y * 0.25
        out[3] += K22_RE * a2 + K22_IM * b2
        out[4] += K22_RE * b2 - K22_IM * a2


@njit(cache=True)
def tide_accel_itrf(x, y, z, sun_itrf, moon_itrf, gm_m3ps2, re_m, gm_sun, gm_moon, dc20_perm_norm, a):
    """Add the step-1 degree-2 solid-tide acceleration [m/s²] (ITRF) at ITRF (x, y, z) [m] to ``a``;
    ``dc20_perm_norm`` is subtracted from ΔC̄20 (0 for a tide-free field)."""
    d = np.empty(5)
    delta_c2(sun_itrf, moon_itrf, gm_m3ps2, re_m, gm_sun, gm_moon, d)
    c20 = d[0] - math.sqrt(5.0) * dc20_perm_norm
    c21, s21, c22, s22 = d[1], d[2], d[3], d[4]
    m00 = -0.5 * c20 + 3.0 * c22
    m11 = -0.5 * c20 - 3.0 * c22
    m22 = c20
    m01 = 3.0 * s22
    m02 = 1.5 * c21
    m12 = 1.5 * s21
    mx = m00 * x + m01 * y + m02 * z
    my = m01 * x + m11 * y + m12 * z
    mz = m02 * x + m12 * y + m22 * z
    q = x * mx + y * my + z * mz
    r2 = x * x + y * y + z * z
    r5 = r2 * r2 * math.sqrt(r2)
    k = gm_m3ps2 * re_m * re_m
    a[0] += k * (2.0 * mx / r5 - 5.0 * q * x / (r5 * r2))
    a[1] += k * (2.0 * my / r5 - 5.0 * q * y / (r5 * r2))
    a[2] += k * (2.0 * mz / r5 - 5.0 * q * z / (r5 * r2))


def tide_acceleration_itrf(r_itrf_m, sun_itrf_m, moon_itrf_m, gm_m3ps2: float, re_m: float,
                           gm_sun: float, gm_moon: float, tide_system: str = "tide_free") -> np.ndarray:
    """Vectorized (N,3) tide acceleration [m/s²] in ITRF (for tests and tools)."""
    if tide_system not in TIDE_SYSTEMS:
        raise ValueError(f"tide_system {tide_system!r}; valid: {', '.join(TIDE_SYSTEMS)}")
    dperm = permanent_dc20_norm() if tide_system == "zero_tide" else 0.0
    r = np.atleast_2d(np.asarray(r_itrf_m, float))
    s = np.broadcast_to(np.atleast_2d(np.asarray(sun_itrf_m, float)), r.shape)
    mo = np.broadcast_to(np.atleast_2d(np.asarray(moon_itrf_m, float)), r.shape)
    out = np.zeros_like(r)
    for i in range(len(r)):
        tide_accel_itrf(r[i, 0], r[i, 1], r[i, 2], np.ascontiguousarray(s[i]), np.ascontiguousarray(mo[i]),
                        gm_m3ps2, re_m, gm_sun, gm_moon, dperm, out[i])
    return out
