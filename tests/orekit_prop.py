"""Orekit NumericalPropagator set up like ops.propagator (tests and bench only; imported after oracle.orekit()).

Same constants: μ, Re and the coefficients come from the same packaged file (ops/data/EGM2008_20.gfc read
by Orekit's ICGEMFormatReader, or another ICGEM file named by ``gravity_file``); ITRF = IERS 2010 with the
sub-daily tidal EOP terms (simpleEOP=false; ops.frames applies them too); Harris-Priester with the same
cosine exponent on the WGS84 ellipsoid, or NRLMSISE-00 with constant space weather (``drag_msis``); Sun and
Moon from Orekit's DE440.
"""
from __future__ import annotations

from importlib import resources

import numpy as np


def _setup_gravity(ok, gravity_file="EGM2008_20.gfc"):
    from pathlib import Path

    from java.io import File
    from org.orekit.data import DataContext, DirectoryCrawler
    from org.orekit.forces.gravity.potential import GravityFieldFactory, ICGEMFormatReader

    if not getattr(ok, "_gravity_crawler", False):
        d = str(resources.files("ops").joinpath("data"))
        DataContext.getDefault().getDataProvidersManager().addProvider(DirectoryCrawler(File(d)))
        ok._gravity_crawler = True
    GravityFieldFactory.clearPotentialCoefficientsReaders()
    GravityFieldFactory.addPotentialCoefficientsReader(ICGEMFormatReader(Path(gravity_file).name, False))


def msis_constant_inputs(f107_sfu: float, f107a_sfu: float, ap: float):
    """An Orekit ``NRLMSISE00InputParameters`` with constant daily and 81-day flux and Ap (all 7 slots)."""
    from jpype import JArray, JDouble, JImplements, JOverride
    from org.orekit.time import AbsoluteDate

    @JImplements("org.orekit.models.earth.atmosphere.NRLMSISE00InputParameters")
    class _Const:
        @JOverride
        def getMinDate(self):
            return AbsoluteDate.PAST_INFINITY

        @JOverride
        def getMaxDate(self):
            return AbsoluteDate.FUTURE_INFINITY

        @JOverride
        def getDailyFlux(self, date):
            return float(f107_sfu)

        @JOverride
        def getAverageFlux(self, date):
            return float(f107a_sfu)

        @JOverride
        def getAp(self, date):
            return JArray(JDouble)([float(ap)] * 7)

    return _Const()


def orekit_propagator(ok, t0_tt_s, r0, v0, degree=20, order=20, drag_hp_n=None, third_body=(),
                      mass_kg=970.0, area_m2=4.0, cd=2.2, pos_tol_m=1e-4, max_step_s=120.0,
                      drag_msis=None, gravity_file="EGM2008_20.gfc"):
    """A configured NumericalPropagator (Cartesian, DP853) from a GCRF state. ``drag_msis``:
    (F10.7 daily, F10.7 81-day, Ap) for Orekit's NRLMSISE00 (default switches) instead of H-P."""
    from org.hipparchus.ode.nonstiff import DormandPrince853Integrator
    from org.orekit.bodies import CelestialBodyFactory, OneAxisEllipsoid
    from org.orekit.forces.drag import DragForce, IsotropicDrag
    from org.orekit.forces.gravity import HolmesFeatherstoneAttractionModel, ThirdBodyAttraction
    from org.orekit.forces.gravity.potential import GravityFieldFactory
    from org.orekit.models.earth.atmosphere import HarrisPriester
    from org.orekit.orbits import CartesianOrbit, OrbitType
    from org.orekit.propagation import SpacecraftState, ToleranceProvider
    from org.orekit.propagation.numerical import NumericalPropagator
    from org.orekit.utils import Constants, PVCoordinates

    _setup_gravity(ok, gravity_file)
    prov = GravityFieldFactory.getNormalizedProvider(int(degree), int(order))
    mu = prov.getMu()
    date = ok.date(t0_tt_s)
    orbit = CartesianOrbit(PVCoordinates(ok.Vector3D(*map(float, r0)), ok.Vector3D(*map(float, v0))),
                           ok.gcrf, date, mu)
    tol = ToleranceProvider.getDefaultToleranceProvider(pos_tol_m).getTolerances(orbit, OrbitType.CARTESIAN)
    integ = DormandPrince853Integrator(1e-3, float(max_step_s), tol[0], tol[1])
    prop = NumericalPropagator(integ)
    prop.setOrbitType(OrbitType.CARTESIAN)
    prop.setInitialState(SpacecraftState(orbit).withMass(float(mass_kg)))
    if degree >= 2:
        prop.addForceModel(HolmesFeatherstoneAttractionModel(ok.itrf, prov))
    if "sun" in third_body:
        prop.addForceModel(ThirdBodyAttraction(CelestialBodyFactory.getSun()))
    if "moon" in third_body:
        prop.addForceModel(ThirdBodyAttraction(CelestialBodyFactory.getMoon()))
    if drag_hp_n is not None or drag_msis is not None:
        earth = OneAxisEllipsoid(Constants.WGS84_EARTH_EQUATORIAL_RADIUS, Constants.WGS84_EARTH_FLATTENING,
                                 ok.itrf)
        if drag_msis is not None:
            from org.orekit.models.earth.atmosphere import NRLMSISE00

            atmo = NRLMSISE00(msis_constant_inputs(*drag_msis), CelestialBodyFactory.getSun(), earth)
        else:
            atmo = HarrisPriester(CelestialBodyFactory.getSun(), earth, float(drag_hp_n))
        prop.addForceModel(DragForce(atmo, IsotropicDrag(float(area_m2), float(cd))))
    return prop, mu


def run(ok, prop, t_tt_s):
    """Propagate through the epochs; (N,3) r, v GCRF."""
    rs, vs = [], []
    for t in t_tt_s:
        st = prop.propagate(ok.date(float(t)))
        pv = st.getPVCoordinates(ok.gcrf)
        rs.append(ok.vec(pv.getPosition()))
        vs.append(ok.vec(pv.getVelocity()))
    return np.array(rs), np.array(vs)


def frozen_state(t0_tt_s, mu=3.986004415e14, alt_m=590e3, inc_deg=94.0, e=0.0012, argp_deg=90.0,
                 raan_deg=30.0, nu_deg=10.0):
    """Osculating Keplerian elements → GCRF Cartesian (two-body relations)."""
    a = 6378137.0 + alt_m
    i, w, O, nu = map(np.radians, (inc_deg, argp_deg, raan_deg, nu_deg))
    p = a * (1 - e * e)
    rn = p / (1 + e * np.cos(nu))
    r_pf = np.array([rn * np.cos(nu), rn * np.sin(nu), 0.0])
    v_pf = np.sqrt(mu / p) * np.array([-np.sin(nu), e + np.cos(nu), 0.0])
    cO, sO, ci, si, cw, sw = np.cos(O), np.sin(O), np.cos(i), np.sin(i), np.cos(w), np.sin(w)
    R = np.array([[cO * cw - sO * sw * ci, -cO * sw - sO * cw * ci, sO * si],
                  [sO * cw + cO * sw * ci, -sO * sw + cO * cw * ci, -cO * si],
                  [sw * si, cw * si, ci]])
    return R @ r_pf, R @ v_pf
