"""Lee et al. 1997 (seed 001) Tables 1-4 and TMLA (seed 000) Table 6 reproduced by ops/maneuvers.py.

Reference numbers: ../shared/reference/seed_tables.md (Lee Table 4 in the resolved row order:
minimum, nominal, maximum density ↔ cycle 41, 21, 13 days).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from ops import maneuvers as mv

# Lee Table 2 rows: (ΔSMA km, ΔV m/s, Δm kg, burn time s); Table 1 initial SMA 7055.76 km, 500 kg,
# 16.7 N, Isp 180 s.
LEE_T2 = [(1.544, 0.823, 0.233, 24.6), (1.381, 0.735, 0.208, 22.0), (2.918, 1.553, 0.439, 46.4),
          (1.209, 0.643, 0.182, 19.2), (0.322, 0.171, 0.048, 5.1)]

# Lee Table 4 (Table 3 spacecraft): density, decay m/day, cycle days, ΔV m/s
LEE_T4 = [("minimum", 2.63e-14, -5.5, 41.0, 0.116),
          ("nominal", 1.00e-13, -20.8, 21.0, 0.221),
          ("maximum", 2.69e-13, -56.0, 13.0, 0.357)]
T3 = dict(sma_m=7063.270e3, ecc=0.0010486, inc_deg=98.127, argp_deg=90.0, area_m2=8.25, mass_kg=400.0,
          cd=2.2, thrust_n=16.7, isp_s=180.0)

# TMLA Table 6: (run, ΔV m/s, fuel kg at Isp 250 s, fuel kg at Isp 600 s), 230 kg spacecraft
TMLA_T6 = [(1, 83.57, 7.71, 3.24), (2, 83.28, 7.68, 3.23), (3, 39.42, 3.67, 1.54), (4, 37.55, 3.50, 1.46),
           (5, 21.73, 2.03, 0.85), (6, 40.76, 3.79, 1.59), (7, 40.59, 3.78, 1.58), (8, 23.78, 2.22, 0.93),
           (9, 23.65, 2.21, 0.92), (10, 40.75, 3.79, 1.59), (11, 40.72, 3.79, 1.59), (12, 40.71, 3.79, 1.58)]


def test_lee_table2_burn_sizing():
    """Lee Table 2, rows 1-5 and the Total row, from the Table 1 inputs and each burn's ΔSMA.
    The table prints 3 decimals / 0.1 s; measured worst rows: ΔV 0.00062 m/s, Δm 0.00040 kg, burn 0.043 s
    (totals 0.00067 m/s, 0.00037 kg, 0.094 s) — tolerances 2x those (issue 19)."""
    burns = mv.size_burns([r[0] * 1e3 for r in LEE_T2], 7055.76e3, 500.0, 16.7, 180.0,
                          inc_rad=math.radians(98.127))
    for (dsma, dv, dm, bt), b in zip(LEE_T2, burns):
        print(f"Lee T2 burn {b.index}: dV {b.dv_t_mps:.4f} ({dv}) dm {b.fuel_kg:.4f} ({dm}) "
              f"t {b.burn_s:.2f} ({bt}) finite-exact {b.burn_exact_s:.2f} s")
        assert b.dv_t_mps == pytest.approx(dv, abs=0.0012)
        assert b.fuel_kg == pytest.approx(dm, abs=0.0008)
        assert b.burn_s == pytest.approx(bt, abs=0.08)
        # the exact constant-thrust duration differs from eq. 34's mean-mass one by O(Δm²): < 1 ms here
        assert abs(b.burn_exact_s - b.burn_s) < 1e-3
    # Total row: 3.926 m/s, 1.111 kg, 117.3 s; Table 1 final mass 498.889 kg
    assert sum(b.dv_t_mps for b in burns) == pytest.approx(3.926, abs=0.0014)
    assert sum(b.fuel_kg for b in burns) == pytest.approx(1.111, abs=0.0008)
    assert sum(b.burn_s for b in burns) == pytest.approx(117.3, abs=0.2)
    assert burns[-1].mass_after_kg == pytest.approx(498.889, abs=0.0008)


@pytest.mark.parametrize("row,rho,decay,cycle,dv", LEE_T4, ids=[r[0] for r in LEE_T4])
def test_lee_table4_maintenance(row, rho, decay, cycle, dv):
    """Lee Table 4, column `row`; the cycle/ΔV model is the section 4.2 parabola between the 4.8 km east
    restart point and 4.8 km west. Measured worst columns: decay 0.53 % (minimum; the table prints
    0.1 m/day), cycle 2.5 % (maximum; printed to whole days, ±3.8 % at 13 d), ΔV 5.6 % (maximum) —
    tolerances 1 % / 5 % / 8 % (2x, 2x, 1.4x: 2x of 5.6 % would be looser than the 10 % it replaces)."""
    inc = math.radians(T3["inc_deg"])
    d = float(mv.decay_rate_mps(T3["sma_m"], T3["area_m2"], T3["mass_kg"], T3["cd"], rho))
    plan = mv.plan_maintenance(T3["sma_m"], T3["ecc"], inc, math.radians(T3["argp_deg"]), d, 5000.0, 4800.0,
                               T3["mass_kg"], T3["thrust_n"], T3["isp_s"], mode="apsis")
    print(f"Lee T4 {row}: decay {plan.decay_m_per_day:.3f} ({decay}) m/day, cycle {plan.cycle_days:.2f} ({cycle}) d, "
          f"dV {plan.dv_mps:.4f} ({dv}) m/s, da {plan.delta_sma_m:.1f} m, drift {plan.initial_drift_km_per_rev:.4f} km/rev")
    assert plan.decay_m_per_day == pytest.approx(decay, rel=0.01)
    assert plan.cycle_days == pytest.approx(cycle, rel=0.05)
    assert plan.dv_mps == pytest.approx(dv, rel=0.08)
    # the parabola returns to the restart point after one cycle and turns at the west point
    assert plan.offset_m(plan.cycle_s) == pytest.approx(4800.0, abs=1.0)
    assert plan.offset_m(0.5 * plan.cycle_s) == pytest.approx(-4800.0, abs=1.0)
    # Δa restarting the cycle is twice the bias (eq. 13 linear): the SMA goes symmetric about ideal
    assert plan.delta_sma_m == pytest.approx(2 * plan.bias_m, rel=1e-3)
    # burn at perigee leaves ω unchanged (eqs. 26-28): post-burn e vector along ω = 90°
    b = plan.burns[0]
    assert math.degrees(math.atan2(b.ey_after, b.ex_after)) == pytest.approx(90.0, abs=1e-9)


def test_linearized_drift_matches_nonlinear():
    """Eq. 13 (quadratic in R) against the non-linear eqs. 1-4: the Δa found for the exact drift change
    of a Δa of 0.1-7.5 km (the acquisition range of Table 2) agrees to 0.01 % of Δa (< 1 m)."""
    inc = math.radians(98.127)
    lin = mv.linearize_drift(7063.27e3, 0.0010486, inc)
    for da in (100.0, 1000.0, 7500.0, -2000.0):
        exact = (mv.track_shift_rad_per_rev(7063.27e3 + da, 0.0010486, inc)
                 - mv.track_shift_rad_per_rev(7063.27e3, 0.0010486, inc))
        got = float(lin.delta_sma_m(exact))
        print(f"eq. 13: da {da} m -> {got:.4f} m")
        assert got == pytest.approx(da, rel=1e-4, abs=1e-3)


def test_drift_of_table4_bias():
    """Lee Table 4 initial drift: the printed initial SMAs (resolved order 7063.378, 7063.476, 7063.580
    km for minimum, nominal, maximum) give drifts of 0.063, 0.121, 0.181 km/rev west by eqs. 1-4
    (printed to 3 decimals: tolerance 1 m/rev)."""
    inc = math.radians(98.127)
    for a0, drift in ((7063.378e3, -0.063), (7063.476e3, -0.121), (7063.580e3, -0.181)):
        got = float(mv.offset_rate_m_per_rev(a0, 0.0010486, inc, 7063.27e3, 0.0010486, inc)) / 1e3
        print(f"Lee T4 drift at {a0/1e3} km: {got:.4f} km/rev ({drift})")
        assert got == pytest.approx(drift, abs=0.001)


def test_tmla_table6_fuel():
    """TMLA Table 6, all 12 runs: fuel for the cycle's ΔV by the rocket equation (eq. 33 of Lee, g0 =
    9.80665), 230 kg, Isp 250 s and 600 s, within 0.01 kg (the table prints 2 decimals)."""
    for run, dv, f250, f600 in TMLA_T6:
        g250 = float(mv.fuel_kg(dv, 230.0, 250.0))
        g600 = float(mv.fuel_kg(dv, 230.0, 600.0))
        print(f"TMLA T6 run {run}: {g250:.4f} ({f250}) {g600:.4f} ({f600}) kg")
        assert g250 == pytest.approx(f250, abs=0.01)
        assert g600 == pytest.approx(f600, abs=0.01)


def test_eq30_both_solutions_and_eq32_limit():
    """Eqs. 26-32: both eq. 31 solutions turn ω to the wanted ω1; at the eq. 32 limit they merge."""
    a, e0, w0 = 7055.76e3, 0.0025, math.radians(94.0)
    ex, ey = e0 * math.cos(w0), e0 * math.sin(w0)
    dv = float(mv.dv_transverse_mps(1544.0, a))
    w1 = math.radians(91.0)
    for u in mv.burn_arg_lat_solutions(dv, ex, ey, w1, a):
        dex, dey = mv.delta_ecc_vector(dv, u, a)
        assert math.degrees(math.atan2(ey + dey, ex + dex)) == pytest.approx(91.0, abs=1e-9)
    dmax = mv.max_argp_change_rad(dv, e0, a)
    # |Δe| = Δa/a (eqs. 22, 26-27) so sin Δω_max = (Δa/a)/e0
    assert math.sin(dmax) == pytest.approx(1544.0 / a / e0, rel=1e-12)
    u1, u2 = mv.burn_arg_lat_solutions(dv, ex, ey, w0 - dmax, a)
    assert abs((u1 - u2 + math.pi) % (2 * math.pi) - math.pi) < 1e-6
    with pytest.raises(ValueError):
        mv.burn_arg_lat_solutions(dv, ex, ey, w0 - 1.01 * dmax, a)


def test_hohmann_pair_preserves_eccentricity():
    """TMLA Hohmann pair (seed 000): halves at u = 0 and 180°; eqs. 26-27 Δe cancel to O(Δa²/a²)."""
    bs = mv.maintenance_burns(400.0, 7063e3, 400.0, 16.7, 180.0, 0.0010486, math.radians(90), math.radians(98),
                              mode="hohmann_pair")
    assert [b.arg_lat_deg for b in bs] == [0.0, 180.0]
    assert math.hypot(bs[-1].ex_after, bs[-1].ey_after - 0.0010486) < 1e-8
    assert bs[1].t_offset_s - bs[0].t_offset_s == pytest.approx(0.5 * float(mv.nodal_period_s(7063e3, math.radians(98))))
    assert sum(b.delta_sma_m for b in bs) == pytest.approx(400.0)


def test_acquisition_reaches_targets():
    """Section 4.1 with the Table 1 inputs: the sequence ends on the ideal SMA and the 4.8 km offset
    (checked on the non-linear eqs. 1-4, 15 to 1 m), the mass by eq. 33 and e moves toward frozen."""
    inc = math.radians(98.127)
    dec = float(mv.decay_rate_mps(7059.5e3, 8.25, 500.0, 2.2, 1e-13))
    plan = mv.plan_acquisition(7055.76e3, 0.0025, math.radians(94.0), inc, -35e3, 7063.27e3, 0.0010486,
                               math.radians(90.0), 4.8e3, 5, 28, dec, 500.0, 16.7, 180.0)
    print(f"acquisition: final offset {plan.final_offset_m:.2f} m, sma {plan.final_sma_m:.2f} m, "
          f"e {plan.final_ecc:.6f}, argp {plan.final_argp_deg:.3f}, dV {plan.total_dv_mps:.4f} m/s")
    assert plan.feasible
    assert plan.final_offset_m == pytest.approx(4800.0, abs=1.0)
    assert plan.final_sma_m == pytest.approx(7063.27e3, abs=1.0)
    assert all(b.delta_sma_m >= 0 for b in plan.burns)
    assert plan.final_mass_kg == pytest.approx(500.0 - plan.total_fuel_kg, abs=1e-9)
    assert abs(plan.final_ecc - 0.0010486) < abs(0.0025 - 0.0010486)


def test_decay_from_ephemeris_two_body_plus_linear():
    """The fit of the osculating SMA removes k·u harmonics: a synthetic SMA series a0 + ȧt + 800 m cos 2u
    (a J2-like short-period term) built from two-body states is recovered to 0.1 m/day."""
    mu = mv.MU_M3PS2
    t = np.arange(0.0, 2 * 86400.0, 30.0)
    adot = -20.0 / 86400.0
    n = math.sqrt(mu / 7.0e6 ** 3)
    u = n * t
    a = 7.0e6 + adot * t + 800.0 * np.cos(2 * u)
    inc = math.radians(98.0)
    rmag = a
    vmag = np.sqrt(mu / a)
    r = np.stack([rmag * np.cos(u), rmag * np.sin(u) * math.cos(inc), rmag * np.sin(u) * math.sin(inc)], axis=1)
    v = np.stack([-vmag * np.sin(u), vmag * np.cos(u) * math.cos(inc), vmag * np.cos(u) * math.sin(inc)], axis=1)
    fit = mv.decay_rate_from_ephemeris(t, r, v)
    print(f"decay fit {fit.decay_m_per_day:.4f} m/day, rms {fit.rms_m:.3f} m")
    assert fit.decay_m_per_day == pytest.approx(-20.0, abs=0.1)


def test_acquisition_phasing_on_a_repeat_grid():
    """With a repeat-grid spacing the target track may be any grid track: the chosen wrap gives a set of
    non-negative burns that ends within 1 m of 4.8 km + m·spacing and on the ideal SMA."""
    inc = math.radians(98.127)
    dec = float(mv.decay_rate_mps(7059.5e3, 8.25, 500.0, 2.2, 1e-13))
    sp = 97.7e3
    plan = mv.plan_acquisition(7055.76e3, 0.0025, math.radians(94.0), inc, -35e3, 7063.27e3, 0.0010486,
                               math.radians(90.0), 4.8e3, 5, 28, dec, 500.0, 16.7, 180.0, track_spacing_m=sp)
    print(f"wraps {plan.wraps}: " + ", ".join(f"{b.delta_sma_m:.0f}" for b in plan.burns) + " m")
    assert plan.feasible and all(b.delta_sma_m > 0 for b in plan.burns)
    assert plan.final_offset_m == pytest.approx(4.8e3 + plan.wraps * sp, abs=1.0)
    assert plan.final_sma_m == pytest.approx(7063.27e3, abs=1.0)
    # the smallest-norm wrap spreads the raise: no burn above twice the mean
    das = [b.delta_sma_m for b in plan.burns]
    assert max(das) < 2 * np.mean(das)
