"""IERS 2010 sub-daily EOP (ops.eop.subdaily_eop) and GCRF↔ITRF (ops.frames) against Orekit 13.1.9.

Orekit options: ``IERSConventions.IERS_2010``, ``FramesFactory.getITRF(IERS_2010, simpleEOP=False)`` —
the EOP history then carries Orekit's tidal correction (``IERS_2010.getEOPTidalCorrection``: the ocean-tide
Tables 8.2ab and 8.3ab of its ``assets/org/orekit/IERS-conventions/2010``, arguments evaluated with TT,
interpolated by Orekit from an hourly grid, 8 points), and the nutation corrections dX, dY of the same
``finals2000A.all`` (astropy-iers-data's, copied into the Orekit data folder by ``tests/oracle.py``).
Orekit does *not* add the libration terms (its Table 5.1a file is not used by any of its classes): the
product does (TN 36 §5.5.1.1), and the comparison below shows their size separately.

Term by term: each row of the product's transcribed tables is compared with the row of Orekit's copy of
the same published table (read from the Orekit jar): the six argument multipliers exactly, the four (or
two) amplitudes to their printed digits.
"""
from __future__ import annotations

import re
import zipfile
from pathlib import Path

import numpy as np
import pytest

from ops import eop, frames
from ops import timescales as ts

ASSETS = "assets/org/orekit/IERS-conventions/2010/"


@pytest.fixture(scope="module")
def ok():
    try:
        from oracle import orekit
    except ImportError:  # pragma: no cover
        from tests.oracle import orekit
    return orekit()


def _orekit_table(name: str, n_amp: int) -> np.ndarray:
    """Rows (6 multipliers + amplitudes) of an Orekit IERS 2010 table file, lines starting '#' skipped."""
    import orekit_jpype

    jar = next(Path(orekit_jpype.__file__).parent.glob("jars/orekit-*.jar"))
    text = zipfile.ZipFile(jar).read(ASSETS + name).decode("utf-8")
    rows = []
    for ln in text.splitlines():
        if ln.lstrip().startswith("#"):
            continue
        m = re.search(r"((?:-?\d+\s+){6})\d{3}\.\d{3}\s+\S+\s+(.*)$", ln)
        if m:
            rows.append([int(x) for x in m.group(1).split()] + [float(x) for x in m.group(2).split()[:n_amp]])
    return np.array(rows, dtype=float)


@pytest.mark.oracle
@pytest.mark.parametrize("table,name,n_amp,n_rows", [
    (eop._TAB_8_2, "tab8.2ab.txt", 4, 71),     # 41 diurnal (8.2a) + 30 semidiurnal (8.2b)
    (eop._TAB_8_3, "tab8.3ab.txt", 2, 71),     # 8.3a + 8.3b
    (eop._TAB_5_1A, "tab5.1a.txt", 4, 10),     # the 10 diurnal libration terms (long-period ones excluded)
])
def test_subdaily_tables_term_by_term_vs_orekit(table, name, n_amp, n_rows):
    ref = _orekit_table(name, n_amp)
    assert ref.shape == (n_rows, 6 + n_amp) and table.shape == ref.shape
    assert np.array_equal(table[:, :6], ref[:, :6])              # argument multipliers, row for row
    assert np.max(np.abs(table[:, 6:] - ref[:, 6:])) < 1e-9       # amplitudes as printed (0.01 μas / 0.001 μs)


@pytest.mark.oracle
def test_subdaily_series_vs_orekit_tidal_correction(ok):
    """ops.eop ocean-tide series (libration off: Orekit has none) vs Orekit's IERS 2010 tidal correction
    [Δx_p, Δy_p, ΔUT1, ΔLOD] at 60 epochs over 3 days of 2018-12 (the Sentinel-3A file's dates)."""
    from org.orekit.time import TimeScalesFactory
    from org.orekit.utils import IERSConventions

    fn = IERSConventions.IERS_2010.getEOPTidalCorrection(TimeScalesFactory.getTimeScales())
    t = 5.988e8 + np.arange(60) * 4321.0
    ref = np.array([list(fn.value(ok.date(x))) for x in t])
    got = eop.subdaily_eop(t, libration=False)
    uas = eop.MICROARCSEC_TO_RAD
    dxy = max(np.abs(got.dxp_rad - ref[:, 0]).max(), np.abs(got.dyp_rad - ref[:, 1]).max()) / uas
    dut1 = np.abs(got.dut1_s - ref[:, 2]).max() * 1e6
    dlod = np.abs(got.dlod_s - ref[:, 3]).max() * 1e6
    print(f"\nsub-daily EOP vs Orekit IERS_2010 tidal correction, {t.size} epochs: pole {dxy:.1e} μas "
          f"(signal up to {np.abs(ref[:, :2]).max() / uas:.0f} μas), UT1 {dut1:.1e} μs (signal "
          f"{np.abs(ref[:, 2]).max() * 1e6:.1f} μs), LOD {dlod:.1e} μs")
    # measured 4.6e-9 μas, 2.7e-10 μs (float rounding of the argument polynomials), LOD 1.2e-3 μs (the
    # product's ±30 s central difference of ΔUT1 against Orekit's analytic derivative); limits ~2x
    assert dxy < 1e-8
    assert dut1 < 6e-10
    assert dlod < 2.5e-3
    # the size of what is checked (README, Frames: "up to ~0.9 mas and 80 µs"): measured 896 µas on the
    # pole and 80.3 µs on UT1 over these 3 days; within 2x either way (the ocean-tide amplitudes of
    # Tables 8.2/8.3 do not move: a factor 2 means a unit or sign slip, not a different day)
    assert 450.0 < np.abs(ref[:, :2]).max() / uas < 1800.0 and 40.0 < np.abs(ref[:, 2]).max() * 1e6 < 160.0
    # libration (Table 5.1a): diurnal, a few tens of μas at most
    lib = eop.subdaily_eop(t)
    dl = np.hypot(lib.dxp_rad - got.dxp_rad, lib.dyp_rad - got.dyp_rad) / uas
    assert 5.0 < dl.max() < 40.0


def _sp3_states(data_dir, step=50):
    from org.orekit.time import AbsoluteDate, TimeScalesFactory

    try:
        from test_export_orekit import _raw_records
    except ImportError:  # pragma: no cover
        from tests.test_export_orekit import _raw_records
    tai = TimeScalesFactory.getTAI()
    raw = _raw_records(data_dir / "ephemeris/sp3/ssas3a20.b18358.e19003.DG_.sp3")[::step]
    dates = [AbsoluteDate(y, mo, d, h, mi, s, tai) for (y, mo, d, h, mi, s), _, _ in raw]
    t = np.array([d.durationFrom(AbsoluteDate.J2000_EPOCH) for d in dates])
    return dates, t, np.array([p for _, p, _ in raw]) * 1e3, np.array([v for _, _, v in raw]) * 0.1


@pytest.mark.oracle
@pytest.mark.slow
@pytest.mark.xdist_group("orekit")
def test_itrf_gcrf_vs_orekit_on_sentinel3a_epochs(ok, data_dir, monkeypatch):
    """The Sentinel-3A SP3 states (ITRF, 263 epochs over 9 days) to GCRF and back, against Orekit's
    ITRF(IERS_2010, simpleEOP=False) ↔ GCRF transform."""
    dates, t, r_itrf, v_itrf = _sp3_states(data_dir)

    def orekit_to(frm, to, r, v):
        out = []
        for k, d in enumerate(dates):
            pv = frm.getTransformTo(to, d).transformPVCoordinates(
                ok.PVCoordinates(ok.Vector3D(*map(float, r[k])), ok.Vector3D(*map(float, v[k]))))
            out.append(np.concatenate([ok.vec(pv.getPosition()), ok.vec(pv.getVelocity())]))
        return np.array(out)

    ref_g = orekit_to(ok.itrf, ok.gcrf, r_itrf, v_itrf)
    r_g, v_g = frames.transform_state(t, r_itrf, v_itrf, "ITRF", "GCRF")
    dr = np.linalg.norm(r_g - ref_g[:, :3], axis=1)
    dv = np.linalg.norm(v_g - ref_g[:, 3:], axis=1)
    ref_i = orekit_to(ok.gcrf, ok.itrf, ref_g[:, :3], ref_g[:, 3:])   # Orekit's way back
    r_i, v_i = frames.transform_state(t, ref_g[:, :3], ref_g[:, 3:], "GCRF", "ITRF")
    dri = np.linalg.norm(r_i - ref_i[:, :3], axis=1)
    # the same without the libration terms Orekit leaves out, and without any sub-daily term
    orig = eop.subdaily_eop
    monkeypatch.setattr(eop, "subdaily_eop", lambda tt, libration=True: orig(tt, libration=False))
    r_nl, _ = frames.transform_state(t, r_itrf, v_itrf, "ITRF", "GCRF")
    monkeypatch.undo()
    dr_nl = np.linalg.norm(r_nl - ref_g[:, :3], axis=1)
    ref_s = orekit_to(ok.itrf_simple, ok.gcrf, r_itrf, v_itrf)
    tide = np.linalg.norm(ref_s[:, :3] - ref_g[:, :3], axis=1)
    print(f"\nITRF→GCRF vs Orekit ITRF(IERS_2010, simpleEOP=false), {t.size} Sentinel-3A epochs: position max "
          f"{dr.max() * 1e3:.2f} mm (rms {np.sqrt(np.mean(dr ** 2)) * 1e3:.2f} mm), velocity max "
          f"{dv.max() * 1e6:.2f} μm/s; GCRF→ITRF {dri.max() * 1e3:.2f} mm; without libration "
          f"{dr_nl.max() * 1e3:.2f} mm; the sub-daily terms themselves up to {tide.max() * 1e3:.1f} mm")
    # measured 1.61 mm (1.34 mm without libration: the rest is the two EOP interpolation schemes,
    # 4-point Lagrange here vs Orekit's Hermite), 2.1 μm/s; issue acceptance 1 cm, goal 2 mm
    assert dr.max() < 2e-3 and dri.max() < 2e-3
    assert dv.max() < 4e-6
    assert dr_nl.max() < 1.6e-3
    assert tide.max() > 0.02          # the terms are there to be checked: 3.5 cm on this file



def test_day_of_matrices_on_the_grid_equals_the_exact_ones():
    """``ops.pointing.gcrf_to_itrf_matrices`` (the attitude stage's day of 1 Hz matrices: Q, W and the ERA
    on a 60 s grid) against ``ops.frames.gcrf_to_itrf_matrix`` at every epoch of a day: measured
    1.4e-5 arcsec about the pole — the exact path's jitter (its UT1 epoch from the MJD in float days,
    0.6 µs: the ERA's second difference at 1 s is 1.4e-5 arcsec) — and 8e-9 arcsec about the equatorial
    axes. Limits 3e-5 and 1e-7 arcsec (3e-5 arcsec is 1 mm at the orbit)."""
    from ops import pointing

    t0 = float(ts.utc_to_tt_s(np.datetime64("2025-10-03T00:00:00"))[0])
    t = t0 + np.arange(0.0, 86400.0, 1.0)
    a = frames.gcrf_to_itrf_matrix(t)
    b = pointing.gcrf_to_itrf_matrices(t)
    d = np.einsum("nij,nkj->nik", a, b)
    w = np.stack([d[:, 2, 1] - d[:, 1, 2], d[:, 0, 2] - d[:, 2, 0], d[:, 1, 0] - d[:, 0, 1]], axis=1) / 2.0
    worst = np.abs(w).max(axis=0) * 206264.806
    print(f"\ngrid vs exact matrices, worst rotation about x, y, z: {worst} arcsec")
    assert worst[2] < 3e-5
    assert worst[:2].max() < 1e-7
