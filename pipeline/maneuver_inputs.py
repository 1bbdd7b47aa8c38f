"""Mission config → inputs of the Lee et al. planner (``ops/maneuvers.py``), shared by ``rgtops plan`` and
the ``maneuver_plan`` stage. SI out; the config's km keys are converted here.

Keys used: ``[spacecraft]`` mass_kg, area_m2, cd, thrust_n, isp_s; ``[orbit]`` inclination_deg,
eccentricity, argp_deg (the ideal frozen orbit), repeat_revs, repeat_days (ideal SMA when
``maneuver.ideal_sma_m = 0``: the mean SMA whose eq. 1 shift is 2π·days/revs); ``[atmosphere]`` model,
density_kgpm3 (eq. 14 decay when model = "constant"); ``[maneuver]`` (see demo.toml).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ops import maneuvers as mv


class PlanInputError(ValueError):
    """The mission config cannot drive the planner (names the key)."""


@dataclass(frozen=True)
class PlanInputs:
    ideal_sma_m: float
    ecc: float
    argp_rad: float
    inc_rad: float
    mass_kg: float
    area_m2: float
    cd: float
    thrust_n: float
    isp_s: float
    band_m: float
    restart_m: float
    west_turn_m: float | None
    burn_mode: str
    initial_sma_m: float
    initial_ecc: float
    initial_argp_rad: float
    initial_offset_m: float
    target_offset_m: float
    n_burns: int
    spacing_revs: int
    track_spacing_m: float
    atmosphere_model: str
    density_kgpm3: float

    cfg: dict | None = None

    def density_kgpm3_at(self, sma_m: float) -> float:
        """Mean density for eq. 14: ``atmosphere.density_kgpm3`` (model constant), else the average of
        the model over one circular revolution at ``sma_m`` (GCRF orbit of ``orbit.raan_deg`` at
        ``orbit.reference_epoch_utc``, 72 points): harris_priester (``hp_n``) or nrlmsise00 with the
        constant ``f107_sfu, f107a_sfu, ap`` of ``[atmosphere]``."""
        if self.atmosphere_model == "constant":
            return self.density_kgpm3
        if self.atmosphere_model not in ("harris_priester", "nrlmsise00") or self.cfg is None:
            raise PlanInputError(f"atmosphere.model = {self.atmosphere_model!r}: the analytic planner needs "
                                 "constant, harris_priester or nrlmsise00; or give the decay explicitly, or run "
                                 "the maneuver_plan stage (decay fitted to the predicted ephemeris)")
        from ops import timescales as ts

        orb, atm = self.cfg["orbit"], self.cfg["atmosphere"]
        t0 = float(np.atleast_1d(ts.utc_to_tt_s(ts.parse_iso(orb["reference_epoch_utc"])))[0])
        return mv.orbit_mean_density_kgpm3(t0, sma_m, self.inc_rad, math.radians(orb["raan_deg"]),
                                           self.atmosphere_model, float(atm["f107_sfu"]), float(atm["f107a_sfu"]),
                                           float(atm["ap"]), float(atm["hp_n"]))

    def decay_mps(self, sma_m: float | None = None) -> float:
        """Eq. 14 decay at ``sma_m`` (default: ideal) with :meth:`density_kgpm3_at`."""
        a = sma_m or self.ideal_sma_m
        return float(mv.decay_rate_mps(a, self.area_m2, self.mass_kg, self.cd, self.density_kgpm3_at(a)))


def plan_inputs(cfg: dict) -> PlanInputs:
    sc, orb, atm, man = cfg["spacecraft"], cfg["orbit"], cfg["atmosphere"], cfg["maneuver"]
    inc = math.radians(orb["inclination_deg"])
    ecc = float(orb["eccentricity"])
    a_id = float(man["ideal_sma_m"])
    if a_id <= 0:
        revs, days = int(orb["repeat_revs"]), int(orb["repeat_days"])
        if revs <= 0 or days <= 0:
            raise PlanInputError("maneuver.ideal_sma_m = 0 needs orbit.repeat_revs and orbit.repeat_days > 0")
        shift = 2 * math.pi * days / revs
        a_id = mv.ideal_sma_for_shift(shift, ecc, inc, guess_m=mv.RE_M + 1e3 * float(orb["altitude_km"]))
    for key, v in (("spacecraft.mass_kg", sc["mass_kg"]), ("spacecraft.thrust_n", sc["thrust_n"]),
                   ("spacecraft.isp_s", sc["isp_s"]), ("maneuver.band_km", man["band_km"])):
        if not v > 0:
            raise PlanInputError(f"{key} must be > 0, got {v}")
    if man["burn_mode"] not in ("hohmann_pair", "apsis"):
        raise PlanInputError(f"maneuver.burn_mode {man['burn_mode']!r}: expected hohmann_pair or apsis")
    a0 = float(man["initial_sma_m"]) or a_id
    wt = float(man["west_turn_km"])
    return PlanInputs(
        ideal_sma_m=a_id, ecc=ecc, argp_rad=math.radians(orb["argp_deg"]), inc_rad=inc,
        mass_kg=float(sc["mass_kg"]), area_m2=float(sc["area_m2"]), cd=float(sc["cd"]),
        thrust_n=float(sc["thrust_n"]), isp_s=float(sc["isp_s"]),
        band_m=1e3 * float(man["band_km"]), restart_m=1e3 * float(man["restart_offset_km"]),
        west_turn_m=None if wt == 0 else 1e3 * wt, burn_mode=man["burn_mode"],
        initial_sma_m=a0, initial_ecc=float(man["initial_eccentricity"]),
        initial_argp_rad=math.radians(man["initial_argp_deg"]),
        initial_offset_m=1e3 * float(man["initial_offset_km"]), target_offset_m=1e3 * float(man["target_offset_km"]),
        n_burns=int(man["acquisition_burns"]), spacing_revs=int(man["burn_spacing_revs"]),
        track_spacing_m=1e3 * float(man["track_spacing_km"]),
        atmosphere_model=str(atm["model"]), density_kgpm3=float(atm["density_kgpm3"]), cfg=cfg)


def maintenance_from_config(cfg: dict, decay_mps: float | None = None) -> mv.MaintenancePlan:
    p = plan_inputs(cfg)
    dec = p.decay_mps() if decay_mps is None else decay_mps
    try:
        return mv.plan_maintenance(p.ideal_sma_m, p.ecc, p.inc_rad, p.argp_rad, dec, p.band_m, p.restart_m,
                                   p.mass_kg, p.thrust_n, p.isp_s, west_turn_m=p.west_turn_m, mode=p.burn_mode)
    except ValueError as exc:
        raise PlanInputError(str(exc)) from None


def acquisition_from_config(cfg: dict, decay_mps: float | None = None) -> mv.AcquisitionPlan:
    p = plan_inputs(cfg)
    dec = p.decay_mps(0.5 * (p.initial_sma_m + p.ideal_sma_m)) if decay_mps is None else decay_mps
    if p.n_burns < 1 or p.spacing_revs < 1:
        raise PlanInputError("maneuver.acquisition_burns and maneuver.burn_spacing_revs must be >= 1")
    try:
        return mv.plan_acquisition(p.initial_sma_m, p.initial_ecc, p.initial_argp_rad, p.inc_rad,
                                   p.initial_offset_m, p.ideal_sma_m, p.ecc, p.argp_rad, p.target_offset_m,
                                   p.n_burns, p.spacing_revs, dec, p.mass_kg, p.thrust_n, p.isp_s,
                                   track_spacing_m=p.track_spacing_m)
    except ValueError as exc:
        raise PlanInputError(str(exc)) from None


@dataclass(frozen=True)
class CommandedBurn:
    """A burn of ``maneuver_commands`` (``schemas/maneuver_commands.py``): impulse epoch (TT s), ΔV RTN."""
    t_tt_s: float
    dv_rtn_mps: tuple[float, float, float]
    maneuver_id: str


def commanded_burns(warehouse, satellite: str, known_before_utc, after_tt_s: float,
                    until_tt_s: float) -> list[CommandedBurn]:
    """The commanded burns of ``satellite`` whose impulse epoch is in (``after_tt_s``, ``until_tt_s``] and
    whose message was created before ``known_before_utc`` (numpy datetime64, UTC; a batch of day D knows
    the commands created before D 00:00). A burn commanded again (impulse within 1 s) is the latest
    message's. [] when no command is stored. Sorted by epoch."""
    if not warehouse.files("maneuver_commands"):
        return []
    t = warehouse.read("maneuver_commands")
    ids = np.asarray(t.column("object_id").to_pylist(), dtype=object)
    created = t.column("created_utc").cast("int64").to_numpy(zero_copy_only=False)
    tt = t.column("impulse_tt_s").to_numpy(zero_copy_only=False)
    limit = np.datetime64(known_before_utc, "ns").astype(np.int64)
    keep = (ids == satellite) & (created < limit) & (tt > after_tt_s) & (tt <= until_tt_s)
    best: dict[int, tuple] = {}
    for k in np.flatnonzero(keep):
        key = int(round(float(tt[k])))
        if key not in best or created[k] > created[best[key]]:
            best[key] = k
    dv = np.stack([t.column(c).to_numpy(zero_copy_only=False) for c in ("dv_r_mps", "dv_t_mps", "dv_n_mps")], axis=1)
    mid = t.column("maneuver_id").to_pylist()
    return [CommandedBurn(float(tt[k]), tuple(float(x) for x in dv[k]), str(mid[k]))
            for k in sorted(best.values(), key=lambda i: tt[i])]
