"""The TMLA on-board ground-track control law (TMLA 1992, section 3, eqs. 5-7, 14-15).

At every ascending node the on-board computer receives a node longitude (from GPS, noisy) and decides
an orbit raise:

- **Mode 1** (after injection or an altitude change): relative error
  ``e_rel = (λⱼ − λⱼ₋₁) − (−DLONG)`` (the measured node-to-node step minus the reference step; the
  track steps *west* by DLONG per orbit). A positive e_rel means the orbit is low (nodes drift east):
  raise by ``Δa = k₁·e_rel / (dλ/da)``. The first time the sign of e_rel changes the nominal altitude is
  reached: the fixed grid starts at that node's estimated longitude and the law switches to mode 2.
- **Mode 2** (fixed grid): ``λ_ref,ⱼ = λ_ref,ⱼ₋₁ − DLONG``, absolute error ``Δλⱼ = λⱼ − λ_ref,ⱼ``
  (east positive, wrapped to ±180°). Eq. 5: ``Δa = (k_d·Δλⱼ + k_r·d(Δλ)/dt) / (dλ/da)`` with the rate
  ``d(Δλ)/dt = (Δλⱼ − Δλⱼ₋₁)/Δt`` and Δt the nodal period expressed in ``rate_time_unit_s`` (default one
  day). The paper calls k_r dimensionless without naming the time unit; with the rate per day the
  PC model reproduces the run-8 maneuver statistics of TMLA section 5 (64.2 % of orbits with a raise,
  mean Δa 18.26 m, error range ≈ 0.8 km; see tests/test_tmla_sim.py), with the rate per orbit
  (Δt = 1) the loop is ~16× less damped and does not. Only a positive Δa is flown (a
  Hohmann raise, TMLA section 3: "otherwise, no maneuver is performed").
- ``dλ/da`` is the derivative of DL = (ωₑ − Ω̇)P with Ω̇ held (TMLA eq. 6 with dP/da = 3P/2a;
  ``ops.repeat.dlong_sensitivity_deg_per_m``).
- Computed gains: eq. 14 ``k_d = 0.08 + F10.7·(0.0083 − 0.325e-4·H + 3.0e-8·H²)`` with H in km and the
  controller's (delayed) flux; eq. 15 gives the PC-simulation rate gain 0.0035 (the GMAS runs of
  Table 5 use 0.001, a configuration value).

- **Hohmann-pair lag** (``lag_fraction`` w₁, numerical fidelity): the raise is two half-burns, at this
  ascending node and at the next descending node, so the coming node step sees only w₀ = 3/4 of Δa (the
  first half-orbit flies the transfer orbit at a + Δa/2) and the step after it the last w₁ = 1/4. With
  uⱼ = (dλ/da)·Δaⱼ the node error obeys eⱼ₊₁ − 2eⱼ + eⱼ₋₁ = −(w₀uⱼ + w₁uⱼ₋₁) − drag instead of the PC
  model's eⱼ₊₁ − 2eⱼ + eⱼ₋₁ = −uⱼ − drag (instantaneous raise, TMLA section 4 assumption 3). That
  quarter-orbit delay costs the loop more phase than the rate term gives: with the eq. 14 gain
  k_d ≈ 0.12 and k_r = 0.001 per day (c = k_r·86400/P ≈ 0.016 per orbit) the largest closed-loop root
  is |z| = 1.0074 per orbit (unstable; stability needs c > w₁·k_d), against 0.9921 in the PC model and
  0.9953 for the constant gain 0.025 (which is why constant gains held the track and eq. 14 did not).
  Compensation: eq. 5 is applied to the error predicted to the raise's effective epoch,
  ``Δa = (k_d·(Δλⱼ + w₁·sⱼ) + k_r·sⱼ/Δt) / (dλ/da)`` with ``sⱼ = Δλⱼ − Δλⱼ₋₁ − w₁·uⱼ₋₁`` the drift of
  the coming step from the raises already flown (the late quarter of the previous one included). The
  closed-loop characteristic polynomial is then exactly the PC model's (|z| = 0.9921 for any k_d); with
  w₁ = 0 the law is eq. 5 unchanged.

Units: longitudes deg, SMA m, flux sfu (1e-22 W m⁻² Hz⁻¹).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ops.repeat import dlong_sensitivity_deg_per_m, nodal_period_s

RATE_GAIN_EQ15 = 0.0035


def displacement_gain_eq14(f107_sfu: float, alt_km: float) -> float:
    """TMLA eq. 14: k_d = 0.08 + F10.7 × (0.0083 − 0.325e-4·H + 3.0e-8·H²), H altitude in km.

    The fit covers the paper's 300-400 km range; H is clamped to it (above ~480 km the quadratic turns
    the gain to ~0 or negative, which would switch the controller off)."""
    h = min(max(alt_km, 300.0), 400.0)
    return 0.08 + f107_sfu * (0.0083 - 0.325e-4 * h + 3.0e-8 * h * h)


def wrap_deg(x: float) -> float:
    return (x + 180.0) % 360.0 - 180.0


@dataclass
class ControlDecision:
    mode: int               # mode used at this node
    error_deg: float        # mode 2: absolute error; mode 1: relative error (deg, east positive)
    rate_deg: float         # d(error)/dt in deg per rate_time_unit_s (mode 2), 0 in mode 1
    gain: float             # displacement gain used
    delta_a_m: float        # commanded SMA raise (>= 0)
    grid_lon_deg: float     # reference longitude at this node (nan before the grid exists)


class TmlaController:
    """State machine of the on-board law. ``start_mode`` 1 (TMLA PC simulation) or 2 (GMAS: the grid
    starts at the first node, "the simulator must start at the correct altitude"). ``mode1_gain`` k₁ > 1
    makes the mode-1 raise overshoot the nominal altitude slightly so that the sign change the paper waits
    for happens even without noise (with k₁ = 1 and no noise the orbit approaches it from below forever).

    ``lag_fraction``: the part of a raise that reaches the node step one orbit late (0 for the PC model's
    instantaneous raise, 1/4 for the Hohmann pair; module docstring).

    ``step(lon_est_deg, a_est_m, i_rad, f107_ctrl_sfu, alt_km)`` is called once per ascending node with
    the estimated node longitude and returns a :class:`ControlDecision`."""

    def __init__(self, dlong_deg: float, gain: float, rate_gain: float, computed_gains: bool,
                 start_mode: int = 1, mode1_gain: float = 1.5, max_delta_a_m: float = 1000.0,
                 rate_time_unit_s: float = 86400.0, lag_fraction: float = 0.0):
        if start_mode not in (1, 2):
            raise ValueError("start_mode must be 1 or 2")
        self.dlong_deg = dlong_deg
        self.gain = gain
        self.rate_gain = rate_gain
        self.computed_gains = computed_gains
        self.mode = start_mode
        self.mode1_gain = mode1_gain
        self.max_delta_a_m = max_delta_a_m
        self.rate_time_unit_s = rate_time_unit_s
        self.prev_lon = None
        self.first_rel_sign = 0
        self.grid = None
        self.prev_err = None
        self.lag_fraction = float(lag_fraction)
        self.prev_dlam = 0.0      # previous flown raise as a node-step change, sens·Δa (deg)

    def step(self, lon_est_deg: float, a_est_m: float, i_rad: float, f107_ctrl_sfu: float,
             alt_km: float) -> ControlDecision:
        """One ascending node: estimated longitude (deg), estimated mean SMA (m), inclination (rad), the
        controller's flux (sfu, already delayed) and altitude (km, for eq. 14)."""
        sens = float(dlong_sensitivity_deg_per_m(a_est_m, 0.0, i_rad))   # eq. 6 (corrected), deg/m
        kd = displacement_gain_eq14(f107_ctrl_sfu, alt_km) if self.computed_gains else self.gain
        if self.mode == 1:
            if self.prev_lon is None:
                self.prev_lon = lon_est_deg
                return ControlDecision(1, 0.0, 0.0, kd, 0.0, math.nan)
            rel = wrap_deg(lon_est_deg - self.prev_lon + self.dlong_deg)
            self.prev_lon = lon_est_deg
            sgn = 1 if rel > 0 else -1
            if self.first_rel_sign == 0:
                self.first_rel_sign = sgn
            if sgn != self.first_rel_sign:
                # nominal altitude reached: the fixed grid starts here (TMLA, Control Mode 2)
                self.mode = 2
                self.grid = lon_est_deg
                self.prev_err = 0.0
                return ControlDecision(1, rel, 0.0, kd, 0.0, self.grid)
            da = self.mode1_gain * rel / sens if rel > 0 else 0.0
            return ControlDecision(1, rel, 0.0, kd, min(da, self.max_delta_a_m), math.nan)
        if self.grid is None:
            self.grid = lon_est_deg
            self.prev_err = 0.0
            return ControlDecision(2, 0.0, 0.0, kd, 0.0, self.grid)
        self.grid = wrap_deg(self.grid - self.dlong_deg)
        err = wrap_deg(lon_est_deg - self.grid)
        dt = float(nodal_period_s(a_est_m, 0.0, i_rad)) / self.rate_time_unit_s
        w1 = self.lag_fraction
        # drift of the coming node step before this node's raise: the last measured step minus the late
        # part of the previous raise; the error predicted to the raise's effective epoch (class docstring)
        step = err - self.prev_err - w1 * self.prev_dlam
        rate = step / dt
        self.prev_err = err
        da = (kd * (err + w1 * step) + self.rate_gain * rate) / sens          # TMLA eq. 5
        da = min(max(da, 0.0), self.max_delta_a_m)
        self.prev_dlam = sens * da
        return ControlDecision(2, err, rate, kd, da, self.grid)
