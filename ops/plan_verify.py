"""Maintenance planning from a predicted ephemeris, and verification of a plan by numerical propagation.

Pure computation (numpy, ``ops.propagator``, ``ops.frames``), SI units, GCRF states, TT seconds.

Planning from a prediction (:func:`plan_from_prediction`)
---------------------------------------------------------
The mean elements of Lee et al. 1997 are replaced by what the prediction shows:
- the secular SMA decay ȧ from the osculating SMA (``ops.maneuvers.decay_rate_from_ephemeris``);
- the ascending-node offsets d_k from the reference grid ``lon_k = lon_ref - k·DLONG`` (TMLA mode 2
  error, ``ops.nodes.ground_track_error``; east positive, metres along the equator). A short
  prediction (< 4 days) is fitted as ``d_k = d0 + v k + κ k²/2`` with the drift acceleration
  κ = -R_e (dS/da) ȧ P_n fixed by the decay and the eq. 12 slope dS/da (Lee section 4.2: the
  parabola; optionally κ scaled by a flux-forecast density ratio). A prediction that covers the
  horizon (the stage propagates the predicted state over it with the flux forecast) is fitted with a
  cubic in k through all nodes. The largest residual (periodic node variations) × 1.5 is a margin
  kept inside the band;
- the band-edge epoch: the first revolution where the parabola reaches the east restart point; there
  the drift is set to the cycle's initial drift -sqrt(2 κ W) by Δa from eq. 13, ΔV by eq. 25; burns
  as a TMLA Hohmann pair (ascending node + next descending node) or at an apsis (Lee eqs. 26-30).

Verification (:func:`verify_plan`)
----------------------------------
The burns are applied in ``ops.propagator.propagate`` (impulsive, RTN, at their node / argument-of-
latitude events) over the planned cycle; the ascending-node offsets of the propagated orbit give the
simulated band extremes, compared with the band — up to the next maintenance: when the propagated
track turns west (at least a quarter band below the restart point) and is back at the restart point
before the planned cycle ends, the nodes after that return are the next plan's (a daily plan burns
there), not this one's; the message says when the next maintenance falls due. The eccentricity vector averaged over one nodal
period before the first burn and after the last, minus the same difference on the orbit propagated
without the burns (its natural motion), gives the simulated Δe, compared with eqs. 26-27.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ops import frames
from ops import maneuvers as mv
from ops.nodes import ground_track_error
from ops.propagator import ForceModel, ImpulsiveBurn, Spacecraft, propagate


# The planning propagations (the stage's horizon and the verification arcs) span weeks at 60 s output
# and need node longitudes to a metre, not 1 Hz states: the step is left to DOP853's error control at
# rtol 1e-11 (mean ~166 s at 590 km with the 20×20 field) under this cap, instead of the propagator's
# 120 s default cap. On the demo's 20-day horizon (NRLMSISE-00, Sun/Moon): 28 % fewer steps, and 0.6 m
# from the same propagation at rtol 1e-13 and 60 s steps, where the 120 s cap gives 0.07 m —
# tests/test_propagator_orekit.py::test_msis_steps_converge_and_the_planning_cap.
PLAN_MAX_STEP_S = 300.0


def _node_lons_deg(events, kind="ascending_node"):
    hits = [e for e in events if e.kind == kind]
    if not hits:
        return np.empty(0), np.empty(0)
    t = np.array([e.t_tt_s for e in hits])
    r = np.array([e.r_m for e in hits])
    v = np.array([e.v_mps for e in hits])
    ri, _ = frames.transform_state(t, r, v, "GCRF", "ITRF")
    return t, np.degrees(np.arctan2(ri[:, 1], ri[:, 0]))


def node_offsets_m(events, lon_ref_deg: float, dlong_deg: float, rev0: int = 0):
    """(t_tt_s, rev, offset_m) of the ascending nodes among propagator events: revs counted rev0, rev0+1,
    ... from the first node; offset = TMLA mode-2 error against lon_ref - rev·DLONG (east positive, m)."""
    t, lon = _node_lons_deg(events)
    rev = rev0 + np.arange(t.size)
    return t, rev, ground_track_error(lon, rev, lon_ref_deg, dlong_deg).error_m


def mean_ecc_vector(t_tt_s, r_m, v_mps, mu_m3ps2: float = mv.MU_M3PS2) -> tuple[float, float]:
    """Osculating (e_x, e_y) (e cos ω, e sin ω, GCRF node) averaged over the samples given (use one nodal
    period of evenly spaced samples: the J2 short-period terms at u and 3u average out)."""
    r = np.asarray(r_m, float)
    v = np.asarray(v_mps, float)
    h = np.cross(r, v)
    evec = np.cross(v, h) / mu_m3ps2 - r / np.linalg.norm(r, axis=1)[:, None]
    node = np.cross(np.array([0.0, 0.0, 1.0]), h)
    node /= np.linalg.norm(node, axis=1)[:, None]
    hhat = h / np.linalg.norm(h, axis=1)[:, None]
    ex = np.einsum("ij,ij->i", evec, node)
    ey = np.einsum("ij,ij->i", evec, np.cross(hhat, node))
    return float(ex.mean()), float(ey.mean())


def arg_lat_rad(r_m, v_mps) -> np.ndarray:
    r = np.atleast_2d(np.asarray(r_m, float))
    v = np.atleast_2d(np.asarray(v_mps, float))
    h = np.cross(r, v)
    node = np.cross(np.array([0.0, 0.0, 1.0]), h)
    node /= np.linalg.norm(node, axis=1)[:, None]
    hhat = h / np.linalg.norm(h, axis=1)[:, None]
    return np.mod(np.arctan2(np.einsum("ij,ij->i", np.cross(node, r), hhat), np.einsum("ij,ij->i", r, node)), 2 * np.pi)


@dataclass
class PlannedBurn:
    """A burn of a plan placed on the prediction: an event-relative schedule for the propagator plus the
    sizing of ops.maneuvers."""
    burn: mv.Burn
    t_tt_s: float                 # predicted impulse epoch
    event: object                 # propagator event kind the burn is tied to
    n: int                        # occurrence of ``event`` counted from the plan start


@dataclass
class PredictionPlan:
    t0_tt_s: float
    decay: mv.DecayFit
    sma_m: float
    nodal_period_s: float
    offset0_m: float              # fitted offset at the first node of the prediction
    drift0_m_per_rev: float
    kappa_m_per_rev2: float
    rev_edge: float | None        # revs after the first node when the restart point is reached
    t_edge_tt_s: float | None
    edge: str                     # east | west | none
    required_drift_m_per_rev: float
    delta_sma_m: float
    dv_mps: float
    cycle_revs: float
    cycle_s: float
    pred_offset_min_m: float
    pred_offset_max_m: float
    burns: list[PlannedBurn] = field(default_factory=list)
    fit_rms_m: float = float("nan")
    margin_m: float = 0.0         # allowance for periodic node variations (module docstring)
    restart_used_m: float = float("nan")   # the restart point the cycle was planned to (after the margin)
    message: str = ""


def nodes_from_events(events):
    """(ascending-node epochs TT s, their ITRF longitudes deg, True when the first node is descending)
    from propagator events."""
    t, lon = _node_lons_deg(events)
    first = next((e.kind for e in events if e.kind in ("ascending_node", "descending_node")), "")
    return t, lon, first == "descending_node"


def plan_from_prediction(t_tt_s, r_m, v_mps, nodes, lon_ref_deg: float, dlong_deg: float, rev0: int,
                         band_m: float, restart_m: float, west_turn_m: float | None, horizon_s: float,
                         mass_kg: float, thrust_n: float, isp_s: float, mode: str = "hohmann_pair",
                         ecc: float | None = None, argp_rad: float | None = None,
                         decay_scale=None, margin_factor: float = 1.5) -> PredictionPlan:
    """Next maintenance maneuver from a predicted ephemeris (GCRF samples) and its nodes
    ``(asc_t_tt_s, asc_lon_deg, descending_first)`` (:func:`nodes_from_events`, or ``ops.nodes``):
    see the module docstring. ``rev0``: revolution number of the first ascending node on the grid.
    ``ecc``/``argp_rad``: the frozen values (default: the prediction's orbit-averaged ones).
    ``decay_scale``: optional vectorized callable of TT epochs giving the decay relative to the
    prediction span (e.g. the ratio of orbit-mean densities under the space-weather forecast); the
    offset beyond the prediction is then integrated with κ·scale(t) instead of the constant-κ parabola,
    and the cycle after the burn uses κ times the mean scale over that cycle.
    Periodic node-longitude variations the parabola does not model (tesseral and luni-solar terms,
    hundreds of metres for a 20×20 field) are kept inside the band by a margin: ``margin_factor`` times
    the largest residual of the offset fit; the restart point becomes min(restart, band - margin) and
    the west turn point max(west, -(band - margin)). The predicted band edges include the margin."""
    t = np.asarray(t_tt_s, float)
    dec = mv.decay_rate_from_ephemeris(t, r_m, v_mps)
    tn, lon_n, desc_first = np.asarray(nodes[0], float), np.asarray(nodes[1], float), bool(nodes[2])
    rev = rev0 + np.arange(tn.size)
    d = ground_track_error(lon_n, rev, lon_ref_deg, dlong_deg).error_m
    if tn.size < 4:
        raise ValueError("the prediction has fewer than 4 ascending nodes")
    r0, v0 = np.asarray(r_m, float), np.asarray(v_mps, float)
    h = np.cross(r0[0], v0[0])
    inc = math.acos(h[2] / np.linalg.norm(h))
    P = float(np.mean(np.diff(tn)))
    k = np.arange(tn.size, dtype=float)
    nper = max(8, int(round(P / np.median(np.diff(t)))))
    ex_m, ey_m = mean_ecc_vector(t[:nper], r0[:nper], v0[:nper])
    e_now = math.hypot(ex_m, ey_m)
    ecc = e_now if ecc is None else ecc
    argp = math.atan2(ey_m, ex_m) if argp_rad is None else argp_rad
    lin = mv.linearize_drift(dec.sma_mean_m, ecc, inc)
    kappa_an = -mv.RE_M * lin.dS_da_rad_per_rev_per_m * dec.decay_mps * P     # eq. 12 slope × decay
    kmax = horizon_s / P
    long_span = (tn[-1] - tn[0]) >= 4 * 86400.0 and decay_scale is None
    if long_span:
        # the prediction covers the horizon itself (propagated with the flux forecast): a cubic in k
        # through all nodes is the smooth offset, its residual the periodic part
        kmax = min(kmax, float(k[-1]))
        coef = np.polyfit(k, d, 3)
        resid = d - np.polyval(coef, k)
        ks = np.linspace(0.0, kmax, int(kmax * 20) + 2)
        dk = np.polyval(coef, ks)
        rate = np.polyval(np.polyder(coef), ks)
        accs = np.polyval(np.polyder(coef, 2), ks)
        d0, v, kappa = float(dk[0]), float(rate[0]), float(accs[0])
    else:
        # d_k - κk²/2 = d0 + v k (least squares), κ from the decay (section 4.2 parabola)
        kappa = kappa_an
        A = np.stack([np.ones_like(k), k], axis=1)
        (d0, v), *_ = np.linalg.lstsq(A, d - 0.5 * kappa * k ** 2, rcond=None)
        resid = d - (d0 + v * k + 0.5 * kappa * k ** 2)
        ks = np.linspace(0.0, kmax, int(kmax * 20) + 2)
        scale = np.ones_like(ks) if decay_scale is None else np.asarray(decay_scale(tn[0] + ks * P), float)
        accs = kappa * scale
        dks = np.diff(ks)
        rate = v + np.concatenate([[0.0], np.cumsum(0.5 * (accs[1:] + accs[:-1]) * dks)])
        dk = d0 + np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * dks)])
    rms = float(np.sqrt(np.mean(resid ** 2)))
    margin = margin_factor * float(np.max(np.abs(resid)))
    if dec.decay_mps >= 0:
        # no drag decay to correct (e.g. Jason-2 at 1336 km, where the fitted SMA rate is noise around
        # zero): no maintenance cycle can be planned; say whether the offsets stay in the band
        out = PredictionPlan(float(t[0]), dec, dec.sma_mean_m, P, float(d0), float(v), float(kappa), None, None,
                             "none", 0.0, 0.0, 0.0, 0.0, 0.0, float(np.min(dk)), float(np.max(dk)), fit_rms_m=rms,
                             margin_m=margin)
        inside = bool(np.all(np.abs(dk) <= band_m - margin / max(margin_factor, 1.0)))
        out.message = (f"predicted SMA does not decay ({dec.decay_m_per_day:+.3f} m/day): no drag-driven maintenance; "
                       f"offsets {np.min(dk):.0f}..{np.max(dk):.0f} m over the {kmax * P / 86400:.1f}-day horizon"
                       + ("" if inside else f", beyond the band ±{band_m:.0f} m: a maneuver of another kind is needed"))
        return out
    restart_m = min(restart_m, band_m - margin)
    west = -restart_m if west_turn_m is None else max(west_turn_m, -(band_m - margin))
    width = restart_m - west
    if restart_m <= 0 or width <= 0:
        out = PredictionPlan(float(t[0]), dec, dec.sma_mean_m, P, float(d0), float(v), float(kappa), None, None,
                             "none", 0.0, 0.0, 0.0, 0.0, 0.0, float(d.min()), float(d.max()), fit_rms_m=rms,
                             margin_m=margin)
        out.message = (f"the band ±{band_m:.0f} m is too narrow for the periodic ground-track variations "
                       f"(±{margin:.0f} m in the prediction): no maintenance cycle fits; widen the band")
        return out
    kc = kappa if kappa > 0 else kappa_an
    v_req = -math.sqrt(2 * kc * width)
    cycle_revs = 2 * -v_req / kc
    # first k > 0 with d(k) = restart moving east, or a west excursion past the band. Past the restart
    # point but already drifting west (a cycle just begun, e.g. replanning the day after a maneuver): no
    # burn now, the next edge is the next eastward crossing. West: the smooth offset plus the periodic
    # amplitude itself (the residual, margin / margin_factor) beyond the band.
    rev_edge, edge = None, "none"
    if dk[0] >= restart_m and rate[0] > 0:
        rev_edge, edge = 0.0, "east"
    else:
        up = np.nonzero((dk[1:] >= restart_m) & (dk[:-1] < restart_m))[0]
        down = np.nonzero(dk < -(band_m - (margin / margin_factor if margin_factor > 0 else margin)))[0]
        if up.size and (not down.size or up[0] < down[0]):
            j = up[0]
            rev_edge = float(ks[j] + (restart_m - dk[j]) / (dk[j + 1] - dk[j]) * (ks[j + 1] - ks[j]))
            edge = "east"
        elif down.size:
            rev_edge, edge = float(ks[down[0]]), "west"
    out = PredictionPlan(float(t[0]), dec, dec.sma_mean_m, P, float(d0), float(v), float(kappa), rev_edge,
                         None if rev_edge is None else float(tn[0] + rev_edge * P), edge, v_req, 0.0, 0.0,
                         cycle_revs, cycle_revs * P, float(np.min(dk)), float(np.max(dk)), fit_rms_m=rms,
                         margin_m=margin)
    if edge == "none":
        out.message = (f"no maneuver needed in the {kmax * P / 86400:.1f}-day horizon: offset "
                       f"{d0:.0f} m, drift {v:.2f} m/rev, acceleration {kappa:.3f} m/rev²")
        return out
    if edge == "west":
        out.message = (f"the track leaves the band to the west after {rev_edge:.1f} revs: the orbit is too high; "
                       "no raising maneuver (a lowering or a new bias is needed)")
        return out
    n_node = int(math.ceil(rev_edge - 1e-9))          # ascending node index (0 = first of the prediction)
    v_edge = float(np.interp(n_node, ks, rate))
    if long_span or decay_scale is not None:
        for _ in range(4):      # κ of the cycle: the mean acceleration over the cycle (inside the horizon)
            kk = np.linspace(n_node, n_node + cycle_revs, 64)
            kc = float(np.mean(np.interp(kk, ks, accs)))
            kc = kc if kc > 0 else kappa_an
            v_req = -math.sqrt(2 * kc * width)
            cycle_revs = 2 * -v_req / kc
        out.kappa_m_per_rev2, out.required_drift_m_per_rev = kc, v_req
        out.cycle_revs, out.cycle_s = cycle_revs, cycle_revs * P
    a_edge = dec.sma_mean_m + dec.decay_mps * (tn[0] + n_node * P - dec.t_ref_tt_s)
    lin_e = mv.linearize_drift(a_edge, ecc, inc)
    da = float(lin_e.delta_sma_m(-(v_req - v_edge) / mv.RE_M))
    t_imp = float(tn[0] + n_node * P)
    bs = mv.maintenance_burns(da, a_edge, mass_kg, thrust_n, isp_s, ecc, argp, inc, mode, frozen_ecc=ecc,
                              t_offset_s=t_imp - t[0])
    planned = []
    if mode == "hohmann_pair":
        planned.append(PlannedBurn(bs[0], t_imp, "ascending_node", n_node + 1))
        planned.append(PlannedBurn(bs[1], t_imp + 0.5 * P, "descending_node", n_node + 1 + int(desc_first)))
    else:
        u_deg = bs[0].arg_lat_deg
        u0 = math.degrees(float(arg_lat_rad(r0[0], v0[0])[0]))
        # occurrences of u = u_deg from the start: one per rev; the first comes before the first node if u0 < u_deg
        n_u = n_node + (2 if u0 < u_deg else 1)
        planned.append(PlannedBurn(bs[0], t_imp + u_deg / 360.0 * P, ("argument_of_latitude", u_deg), n_u))
    out.burns = planned
    out.restart_used_m = float(restart_m)
    out.delta_sma_m = da
    out.dv_mps = float(sum(b.dv_t_mps for b in bs))
    # predicted extremes: before the edge, the parabola; after, the cycle between restart and west turn
    pre = dk[ks <= rev_edge]
    out.pred_offset_min_m = float(min(pre.min(), west)) - margin
    out.pred_offset_max_m = float(max(pre.max(), restart_m, np.interp(n_node, ks, dk))) + margin
    out.message = (f"maintenance at rev {n_node} of the prediction (offset {restart_m:.0f} m reached): "
                   f"Δa {da:.1f} m, ΔV {out.dv_mps:.4f} m/s, cycle {out.cycle_s / 86400:.2f} days"
                   + (f", margin ±{margin:.0f} m for periodic variations" if margin > 1.0 else ""))
    return out


@dataclass
class PlanVerification:
    passed: bool
    status: str                   # passed | failed
    sim_offset_min_m: float
    sim_offset_max_m: float
    pred_offset_min_m: float
    pred_offset_max_m: float
    band_m: float
    sim_dex: float
    sim_dey: float
    pred_dex: float
    pred_dey: float
    burn_epochs_tt_s: list[float]
    node_t_tt_s: np.ndarray
    node_offset_m: np.ndarray
    message: str


def verify_plan(t0_tt_s: float, r0_m, v0_mps, plan: PredictionPlan, span_s: float, force: ForceModel,
                spacecraft: Spacecraft, lon_ref_deg: float, dlong_deg: float, rev0: int, band_m: float,
                ecc_tol: float = 2e-6, step_s: float = 60.0, space_weather=None,
                reference=None, max_step_s: float = PLAN_MAX_STEP_S) -> PlanVerification:
    """Propagate from (t0, r0, v0) GCRF over ``span_s`` with the plan's burns at their events and check:
    every ascending-node offset inside ±band_m, and the orbit-averaged e-vector change across the burns
    within ``ecc_tol`` of eqs. 26-27.

    ``reference``: a no-burn ``Trajectory`` of the same orbit and force model from t0 (with node
    events and dense output) covering the first burn, e.g. the stage's horizon propagation. Then the
    burn arc starts 1.5 revolutions before the first burn from the reference's state, the reference
    supplies the nodes before that and the no-burn e-vector windows (no second propagation)."""
    P = plan.nodal_period_s
    t_end = t0_tt_s + span_s
    t_start = t0_tt_s
    if reference is not None and plan.burns:
        t_start = max(t0_tt_s, plan.burns[0].t_tt_s - 1.5 * P)
    if t_start > t0_tt_s:
        rs, vs = reference.interpolate(np.array([t_start]))
        r_s, v_s = rs[0], vs[0]
        pre_events = [e for e in reference.events if e.t_tt_s < t_start]
    else:
        r_s, v_s = np.asarray(r0_m, float), np.asarray(v0_mps, float)
        pre_events = []
    burns = []
    u_s = math.degrees(float(arg_lat_rad(r_s, v_s)[0]))
    for pb in plan.burns:
        n = pb.n
        if t_start > t0_tt_s:     # recount the event occurrences from the new start
            if isinstance(pb.event, tuple):
                first = t_start + ((pb.event[1] - u_s) % 360.0) / 360.0 * P
                n = 1 + max(0, int(round((pb.t_tt_s - first) / P)))
            else:
                n = pb.n - sum(1 for e in pre_events if e.kind == pb.event)
        burns.append(ImpulsiveBurn.at_event(pb.event, n, (pb.burn.dv_r_mps, pb.burn.dv_t_mps, pb.burn.dv_n_mps)))
    t_out = t_start + np.arange(0.0, t_end - t_start + step_s / 2, step_s)
    tr = propagate(t_start, r_s, v_s, t_out, force=force, spacecraft=spacecraft, burns=burns,
                   space_weather=space_weather, max_step_s=max_step_s,
                   events=("ascending_node", "descending_node") + tuple(
                       pb.event for pb in plan.burns if isinstance(pb.event, tuple)))
    tn, rev, d = node_offsets_m(pre_events + list(tr.events), lon_ref_deg, dlong_deg, rev0)
    epochs = [b.t_tt_s for b in tr.burns]
    next_note = ""
    if epochs and np.isfinite(plan.restart_used_m) and d.size:
        # the next maintenance: the first node after the propagated west turn (the lowest offset after
        # the last burn) back at the restart point — where the next daily plan burns. A cycle that
        # returns earlier than planned (a drift acceleration larger than the horizon's, e.g. beyond a
        # 20-day forecast) is checked up to there, not up to its planned end
        after = np.flatnonzero(tn > epochs[-1])
        if after.size:
            turn = after[int(np.argmin(d[after]))]
            back = np.flatnonzero((np.arange(d.size) > turn) & (d >= plan.restart_used_m))
            # only a real turn counts (a burn too weak to turn the track west keeps every node checked)
            if back.size and d[turn] < plan.restart_used_m - 0.25 * band_m:
                k_end = int(back[0])
                planned_end = epochs[0] + plan.cycle_s
                next_note = (f"; next maintenance due {(tn[k_end] - epochs[0]) / 86400:.2f} days after the burn "
                             f"(planned cycle {plan.cycle_s / 86400:.2f} days)")
                if tn[k_end] < planned_end:
                    tn, rev, d = tn[:k_end + 1], rev[:k_end + 1], d[:k_end + 1]
    if epochs:
        before = (tr.t_tt_s >= epochs[0] - P) & (tr.t_tt_s < epochs[0])
        after = (tr.t_tt_s > epochs[-1]) & (tr.t_tt_s <= epochs[-1] + P)
        if before.sum() < 8:                 # burn within the first period: average one period later on the free arc
            before = (tr.t_tt_s < epochs[0])
        exb, eyb = mean_ecc_vector(tr.t_tt_s[before], tr.r_m[before], tr.v_mps[before])
        exa, eya = mean_ecc_vector(tr.t_tt_s[after], tr.r_m[after], tr.v_mps[after])
        # the same windows on the orbit without the burns: the natural motion of e (lunisolar, tesseral
        # and odd-zonal terms that one period of averaging leaves) is removed from the difference
        n_ref = int(np.searchsorted(tr.t_tt_s, epochs[-1] + P, side="right")) + 1
        if reference is not None and reference.t_tt_s[-1] >= tr.t_tt_s[n_ref - 1]:
            rr, rv = reference.interpolate(tr.t_tt_s[:n_ref])
        else:
            ref = propagate(t_start, r_s, v_s, tr.t_tt_s[:n_ref], force=force, spacecraft=spacecraft,
                            space_weather=space_weather, max_step_s=max_step_s)
            rr, rv = ref.r_m, ref.v_mps
        tt = tr.t_tt_s[:n_ref]
        bref, aref = before[:n_ref], after[:n_ref]
        rxb, ryb = mean_ecc_vector(tt[bref], rr[bref], rv[bref])
        rxa, rya = mean_ecc_vector(tt[aref], rr[aref], rv[aref])
        sdx, sdy = (exa - exb) - (rxa - rxb), (eya - eyb) - (rya - ryb)
    else:
        sdx = sdy = 0.0
    e0x = e0y = 0.0
    pdx = pdy = 0.0
    if plan.burns:
        b0 = plan.burns[0].burn
        # the burns' e_after are cumulative from the plan's e vector; Δe = last e_after - e before
        k = math.sqrt(b0.sma_before_m / mv.MU_M3PS2)
        e0x = b0.ex_after - 2 * math.cos(math.radians(b0.arg_lat_deg)) * k * b0.dv_t_mps
        e0y = b0.ey_after - 2 * math.sin(math.radians(b0.arg_lat_deg)) * k * b0.dv_t_mps
        pdx, pdy = plan.burns[-1].burn.ex_after - e0x, plan.burns[-1].burn.ey_after - e0y
    in_band = bool(d.size) and bool(np.all(np.abs(d) <= band_m))
    e_ok = math.hypot(sdx - pdx, sdy - pdy) <= ecc_tol
    n_ok = len(epochs) == len(plan.burns)
    passed = in_band and e_ok and n_ok
    msg = (f"{'passed' if passed else 'failed'}: {d.size} nodes, offsets {d.min():.0f}..{d.max():.0f} m "
           f"(band ±{band_m:.0f} m, predicted {plan.pred_offset_min_m:.0f}..{plan.pred_offset_max_m:.0f} m); "
           f"Δe simulated ({sdx:.2e}, {sdy:.2e}) vs predicted ({pdx:.2e}, {pdy:.2e})"
           + ("" if n_ok else f"; {len(epochs)} of {len(plan.burns)} burns applied") + next_note) if d.size else "failed: no nodes"
    return PlanVerification(passed, "passed" if passed else "failed", float(d.min()) if d.size else float("nan"),
                            float(d.max()) if d.size else float("nan"), plan.pred_offset_min_m,
                            plan.pred_offset_max_m, band_m, sdx, sdy, pdx, pdy, epochs, tn, d, msg)
