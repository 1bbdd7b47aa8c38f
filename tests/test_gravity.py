"""Gravity-field readers (the quirks of the staged real files) and the spherical-harmonic acceleration
against Orekit's HolmesFeatherstoneAttractionModel and the closed-form J2."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ops import gravity

POINTS_ITRF_M = np.array([
    [6968137.0, 0.0, 0.0],
    [1.2e5, -3.1e5, 6.95e6],          # near the pole (86° latitude)
    [-4.1e6, 3.3e6, -4.4e6],
    [2.0e6, 6.5e6, 1.0e5],
    [-42164e3 * 0.6, 42164e3 * 0.8, 1e3],   # GEO radius
])


def test_egm2008_fortran_exponent_and_header(data_dir):
    f = gravity.load_gravity(str(data_dir / "gravity" / "EGM2008_120.gfc"))
    # C00 written "1.0d0" (Fortran exponent) — read as 1; header GM/radius of EGM2008
    assert f.c[0, 0] == 1.0
    assert f.degree == 120 and f.mu_m3ps2 == 3.986004415e14 and f.re_m == 6378136.3
    assert f.tide_system == "tide_free"
    # EGM2008 C̄20 (Pavlis et al. 2012 model file, line "gfc 2 0")
    assert f.c[2, 0] == -0.484165143790815e-03


def test_packaged_model_is_the_truncated_egm2008(data_dir):
    full = gravity.load_gravity(str(data_dir / "gravity" / "EGM2008_120.gfc"))
    pkg = gravity.load_gravity("EGM2008_20.gfc")
    assert pkg.degree == 20
    assert np.array_equal(pkg.c, full.c[:21, :21]) and np.array_equal(pkg.s, full.s[:21, :21])
    assert "truncated to degree and order 20" in pkg.header


def test_jgm3_ordered_by_order_with_stray_header_line(data_dir):
    f = gravity.load_gravity(str(data_dir / "gravity" / "JGM3.gfc"))
    assert f.degree == 70
    # JGM-3 (Tapley et al. 1996) C̄20, and a last-order coefficient read regardless of record order
    assert f.c[2, 0] == -0.484169548456e-03
    assert f.c[70, 70] != 0.0 and f.s[70, 70] != 0.0


def test_egm_ascii_format(data_dir):
    f = gravity.load_gravity(str(data_dir / "gravity" / "EGM96-truncated-21x21"))
    assert f.degree == 21
    assert f.c[2, 0] == -0.484165371736e-03   # EGM96 C̄20 (Lemoine et al. 1998)


def test_bad_lines_name_file_and_line():
    text = "earth_gravity_constant 3.986e14\nradius 6378136.3\nend_of_head ====\ngfc 2 0 -4.8e-4 0\ngfc 3 x 1 2\n"
    with pytest.raises(gravity.GravityFileError) as ei:
        gravity.parse_gfc(text, "bad.gfc")
    assert ei.value.line == 5 and "bad.gfc:5" in str(ei.value)
    with pytest.raises(gravity.GravityFileError) as ei:
        gravity.parse_egm("2 0 -4.8e-4 0 0 0\n3 1 1.0e-6\n", "bad.egm")
    assert ei.value.line == 2


def test_numba_and_numpy_paths_agree():
    f = gravity.load_gravity(str(gravity.DEFAULT_MODEL))
    a_np = gravity.accel_field_numpy(POINTS_ITRF_M, f)
    out = np.empty(3)
    for k, p in enumerate(POINTS_ITRF_M):
        gravity.accel_field_one(*p, f.mu_m3ps2, f.re_m, f.c, f.s, 20, 20, out)
        # same recursion, different evaluation order: agreement to a few ulp of |a| (1e-15 relative)
        assert np.linalg.norm(out - a_np[k]) < 1e-14 * np.linalg.norm(a_np[k])


def test_j2_matches_closed_form():
    f = gravity.load_gravity("EGM2008_20.gfc").truncated(2, 0)
    a = gravity.accel_field_numpy(POINTS_ITRF_M, f)
    aj = gravity.accel_j2_numpy(POINTS_ITRF_M, f.mu_m3ps2, f.re_m, f.j2)
    rel = np.linalg.norm(a - aj, axis=1) / np.linalg.norm(aj, axis=1)
    print(f"J2 recursion vs closed form (Vallado eq. 8-30): max relative {rel.max():.2e}")
    assert rel.max() < 1e-14   # two algebraically identical formulas: rounding only


@pytest.mark.oracle
@pytest.mark.xdist_group("orekit")
def test_field_vs_orekit_holmes_featherstone(data_dir):
    from oracle import orekit
    from orekit_prop import _setup_gravity

    ok = orekit()
    _setup_gravity(ok)
    from org.orekit.forces.gravity import HolmesFeatherstoneAttractionModel
    from org.orekit.forces.gravity.potential import GravityFieldFactory

    for deg in (20, 8):
        prov = GravityFieldFactory.getNormalizedProvider(deg, deg)
        hf = HolmesFeatherstoneAttractionModel(ok.itrf_simple, prov)
        f = gravity.load_gravity("EGM2008_20.gfc", deg, deg)
        a_np = gravity.accel_field_numpy(POINTS_ITRF_M, f)
        worst = 0.0
        for k, p in enumerate(POINTS_ITRF_M):
            g = np.array(hf.gradient(ok.date(8.1e8), ok.Vector3D(*map(float, p)), prov.getMu()))
            r = np.linalg.norm(p)
            central = -f.mu_m3ps2 * p / r ** 3
            worst = max(worst, np.linalg.norm((a_np[k] - central) - g) / np.linalg.norm(a_np[k]))
        print(f"{deg}x{deg} EGM2008 vs Orekit Holmes-Featherstone: max |Δa|/|a| = {worst:.2e}")
        assert worst < 1e-12   # issue requirement; two stable recursions in double precision


@pytest.mark.oracle
@pytest.mark.xdist_group("orekit")
def test_eigen6s_time_variable_vs_orekit(data_dir):
    """EIGEN-6S gfct/trnd/acos/asin evaluated at an epoch, against Orekit's ICGEM reader at that date."""
    from oracle import orekit

    ok = orekit()
    from java.io import File
    from org.orekit.data import DataContext, DirectoryCrawler
    from org.orekit.forces.gravity.potential import GravityFieldFactory, ICGEMFormatReader

    from ops import timescales as ts

    text = (data_dir / "gravity" / "eigen-6s-truncated").read_text(encoding="latin-1")
    t = float(ts.utc_to_tt_s(np.datetime64("2012-07-15T06:00:00"))[0])
    f = gravity.parse_gfc(text, "eigen-6s-truncated", epoch_tt_s=t)
    DataContext.getDefault().getDataProvidersManager().addProvider(DirectoryCrawler(File(str(data_dir / "gravity"))))
    GravityFieldFactory.clearPotentialCoefficientsReaders()
    GravityFieldFactory.addPotentialCoefficientsReader(ICGEMFormatReader("eigen-6s-truncated", False))
    prov = GravityFieldFactory.getNormalizedProvider(20, 20)
    h = prov.onDate(ok.date(t))

    def worst_diff(fld):
        return max(max(abs(h.getNormalizedCnm(n, m) - fld.c[n, m]), abs(h.getNormalizedSnm(n, m) - fld.s[n, m]))
                   for n in range(2, 21) for m in range(n + 1))

    # Orekit reads the reference epoch "20050101" as 12:00 TT; we read it as 00:00 TT (the ICGEM
    # yyyymmdd[.hhmm] layout with hhmm absent). Evaluating ours 12 h earlier aligns the conventions.
    aligned = gravity.parse_gfc(text, "eigen-6s-truncated", epoch_tt_s=t - 43200.0)
    w_aligned, w_ours = worst_diff(aligned), worst_diff(f)
    GravityFieldFactory.clearPotentialCoefficientsReaders()
    print(f"EIGEN-6S at 2012-07-15T06Z vs Orekit: max |ΔC̄,ΔS̄| = {w_aligned:.1e} (same t0 convention), "
          f"{w_ours:.1e} (ours: t0 at 00:00)")
    at_j2000 = gravity.parse_gfc(text, "eigen-6s-truncated", epoch_tt_s=0.0)
    assert abs(f.c[2, 0] - at_j2000.c[2, 0]) > 1e-10   # 12.5 years of trend (-1.26e-11/yr) on C̄20
    assert w_aligned < 1e-20      # same formula, same inputs: rounding only
    assert w_ours < 5e-12         # half a day of the annual terms (≤ 1e-10 amplitude): ~1e-12


@pytest.mark.oracle
@pytest.mark.xdist_group("orekit")
def test_readers_and_degree_120_vs_orekit(data_dir):
    """JGM3 (order-major records, stray header line) and EGM96 (NGA format) read by Orekit's own readers
    give the same coefficients; the 120×120 EGM2008 acceleration matches Holmes-Featherstone (stability)."""
    from oracle import orekit

    ok = orekit()
    from java.io import File
    from org.orekit.data import DataContext, DirectoryCrawler
    from org.orekit.forces.gravity import HolmesFeatherstoneAttractionModel
    from org.orekit.forces.gravity.potential import EGMFormatReader, GravityFieldFactory, ICGEMFormatReader

    DataContext.getDefault().getDataProvidersManager().addProvider(DirectoryCrawler(File(str(data_dir / "gravity"))))
    try:
        for fname, reader, nmax in (("JGM3.gfc", ICGEMFormatReader("JGM3.gfc", False), 70),
                                    ("EGM96-truncated-21x21", EGMFormatReader("EGM96-truncated-21x21", False), 21)):
            GravityFieldFactory.clearPotentialCoefficientsReaders()
            GravityFieldFactory.addPotentialCoefficientsReader(reader)
            h = GravityFieldFactory.getNormalizedProvider(nmax, nmax).onDate(ok.date(0.0))
            f = gravity.load_gravity(str(data_dir / "gravity" / fname))
            worst = max(max(abs(h.getNormalizedCnm(n, m) - f.c[n, m]), abs(h.getNormalizedSnm(n, m) - f.s[n, m]))
                        for n in range(2, nmax + 1) for m in range(n + 1))
            print(f"{fname}: max |ΔC̄,ΔS̄| vs Orekit's reader {worst:.1e}")
            assert worst == 0.0   # the same decimal strings parsed to the same doubles
        GravityFieldFactory.clearPotentialCoefficientsReaders()
        GravityFieldFactory.addPotentialCoefficientsReader(ICGEMFormatReader("EGM2008_120.gfc", False))
        prov = GravityFieldFactory.getNormalizedProvider(120, 120)
        hf = HolmesFeatherstoneAttractionModel(ok.itrf_simple, prov)
        f = gravity.load_gravity(str(data_dir / "gravity" / "EGM2008_120.gfc"))
        tab = gravity.field_tables(120)
        vw = np.zeros((2, 122, 122))
        out = np.empty(3)
        worst = 0.0
        for p in POINTS_ITRF_M:
            gravity.accel_field_tab(*p, f.mu_m3ps2, f.re_m, f.c, f.s, 120, 120, tab, vw, out)
            g = np.array(hf.gradient(ok.date(8.1e8), ok.Vector3D(*map(float, p)), prov.getMu()))
            central = -f.mu_m3ps2 * p / np.linalg.norm(p) ** 3
            worst = max(worst, np.linalg.norm((out - central) - g) / np.linalg.norm(out))
        print(f"120x120 EGM2008 vs Orekit Holmes-Featherstone: max |Δa|/|a| = {worst:.2e}")
        assert worst < 1e-12
    finally:
        GravityFieldFactory.clearPotentialCoefficientsReaders()
