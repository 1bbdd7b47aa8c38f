"""One fuzz target per reader: seeds from ``../shared/data`` and a ``check`` that knows the documented errors.

``TARGETS[name]`` is a :class:`Target`:

- ``seeds()`` → ``[(file name, bytes)]``: real staged files (big ones cut to a head slice: the first lines
  plus the file's last lines, so that trailers such as SP3 ``EOF`` or XML closing tags stay), or, for
  products the project writes itself (uplink loads, AEM, OPM, reference-track CSV, target requests), texts
  produced by the project's writers from real inputs or documented examples;
- ``check(data, name)`` parses and returns ``("ok", None)`` for a valid result, ``("refused", exc)`` for
  the reader's documented rejection (``IngestError`` naming this file and a line within it,
  ``GravityFileError``, ``ConfigError``, ``LoadFormatError``, ``AemFormatError``, ``OPMError``) and lets
  anything else propagate: that is a bug. A valid ingest parse must also give tables that conform to
  their schemas and split by date exactly as the ingest service does.
- ``time_limit_s`` per input and ``mem_factor``: the peak traced memory may be at most
  ``MEM_BASE_BYTES + mem_factor × len(input)``.
"""
from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Callable

ROOT = Path(__file__).resolve().parents[2]
SHARED = Path(os.environ.get("RGTOPS_SHARED", ROOT.parent / "shared"))
DATA = SHARED / "data"
MEM_BASE_BYTES = 48 << 20   # interpreter/numpy/pyarrow working set of one parse, independent of the input


@dataclass
class Target:
    name: str
    seeds: Callable[[], list[tuple[str, bytes]]]
    check: Callable[[bytes, str], tuple]
    time_limit_s: float = 10.0
    mem_factor: float = 300.0
    doc: str = ""
    extra: dict = field(default_factory=dict)

    def mem_limit(self, n: int) -> int:
        return int(MEM_BASE_BYTES + self.mem_factor * n)


# ------------------------------------------------------------------------------------------ slicing
def head_slice(data: bytes, n_head: int, n_tail: int = 0) -> bytes:
    """The first ``n_head`` lines and the last ``n_tail`` lines of a file (whole file when shorter)."""
    ls = data.split(b"\n")
    if len(ls) <= n_head + n_tail + 1:
        return data
    return b"\n".join(ls[:n_head] + (ls[-n_tail - 1:] if n_tail else [b""]))


def xml_slice(data: bytes, element: bytes, n: int, close_from: bytes) -> bytes:
    """Keep the first ``n`` ``</element>`` closings, then the text from the last ``close_from`` on."""
    end = b"</" + element + b">"
    i = -1
    for _ in range(n):
        j = data.find(end, i + 1)
        if j < 0:
            return data
        i = j
    k = data.rfind(close_from)
    return data[:i + len(end)] + b"\n" + data[k:]


def _read(rel: str) -> bytes:
    return (DATA / rel).read_bytes()


# ------------------------------------------------------------------------------------------ checks
def _line_ok(line, data: bytes) -> bool:
    """A line number inside the file (counting LF, or every line break ``str.splitlines`` knows: CR,
    VT, FF, FS/GS/RS, NEL ... as a reader that splits text lines does)."""
    n = max(data.count(b"\n"), len(data.decode("latin-1").splitlines()))
    return isinstance(line, int) and 0 <= line <= n + 2


def ingest_check(module: str, **options):
    """check() for ``pipeline.ingest.<module>.parse`` with ``IngestOptions(**options)``."""
    def check(data: bytes, name: str):
        import importlib

        from pipeline.ingest import service
        from pipeline.ingest.base import IngestError, IngestOptions, SourceFile
        from schemas import base as schemas

        mod = importlib.import_module(f"pipeline.ingest.{module}")
        src = SourceFile(name, name, hashlib.sha256(data).hexdigest())
        try:
            res = mod.parse(data, src, IngestOptions(**options))
        except IngestError as exc:
            assert exc.file == name, f"IngestError names {exc.file!r}, not the file {name!r}: {exc}"
            assert _line_ok(exc.line, data), f"IngestError line {exc.line!r} outside the file: {exc}"
            assert exc.reason, f"IngestError without a reason: {exc!r}"
            return ("refused", exc)
        for tname, t in res.tables.items():  # what the service does next must not fail either
            service._split_by_date(schemas.get(tname), t, res.meta)
            assert_finite(tname, t)
        return ("ok", None)
    return check


def assert_finite(tname: str, t) -> None:
    """No NaN/inf stored as a value: a missing number is a null, never a NaN (the stages would propagate it)."""
    import numpy as np
    import pyarrow as pa
    import pyarrow.compute as pc

    for f in t.schema:
        if pa.types.is_floating(f.type):
            c = t.column(f.name)
            bad = pc.sum(pc.invert(pc.is_finite(c))).as_py() if c.null_count < len(c) else 0
            assert not bad, f"{tname}.{f.name}: {bad} non-finite values accepted (first at row " \
                            f"{int(np.flatnonzero(~np.isfinite(c.to_numpy(zero_copy_only=False)))[0])})"


def detect_check(data: bytes, name: str):
    """Any bytes through content detection then the detected parser (the ingest path, without I/O)."""
    from pipeline.ingest import registry

    mod = registry.detect_format(data[:registry.HEAD_BYTES], name)
    if mod is None:
        return ("refused", None)
    return ingest_check(mod.__name__.rsplit(".", 1)[-1])(data, name)


def targets_check(data: bytes, name: str):
    from pipeline.ingest.base import IngestError
    from pipeline.ingest.targets import parse_targets

    try:
        parse_targets(data, name)
    except IngestError as exc:
        assert exc.file == name and _line_ok(exc.line, data) and exc.reason, repr(exc)
        return ("refused", exc)
    return ("ok", None)


def _gravity(kind: str):
    def check(data: bytes, name: str):
        from ops.gravity import GravityFileError, parse_egm, parse_gfc

        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            # load_gravity reads text files; an undecodable byte is refused before parsing (see _gravity_text)
            text = data.decode("latin-1")
        try:
            f = parse_gfc(text, name) if kind == "gfc" else parse_egm(text, name)
        except GravityFileError as exc:
            assert exc.file == name and exc.reason, repr(exc)
            assert exc.line is None or _line_ok(exc.line, data), repr(exc)
            return ("refused", exc)
        import numpy as np

        assert np.isfinite(f.c).all() and np.isfinite(f.s).all(), "non-finite coefficient accepted"
        assert np.isfinite(f.mu_m3ps2) and f.mu_m3ps2 > 0 and np.isfinite(f.re_m) and f.re_m > 0, \
            f"GM {f.mu_m3ps2} / radius {f.re_m} accepted"
        return ("ok", None)
    return check


def toml_check(data: bytes, name: str):
    """A mission TOML file through ``load_mission`` (the ``--mission`` path)."""
    from pipeline.config import ConfigError, load_mission

    with tempfile.TemporaryDirectory(prefix="rgtops-fuzz-") as d:
        p = Path(d) / name
        p.write_bytes(data)
        try:
            load_mission(p)
        except ConfigError as exc:
            assert str(exc), "ConfigError without a message"
            return ("refused", exc)
    return ("ok", None)


def sets_check(data: bytes, name: str):
    """``--set`` items (one per line of the input) through ``apply_sets``."""
    from pipeline.config import ConfigError, apply_sets, demo_defaults

    items = data.decode("utf-8", "replace").split("\n")
    try:
        apply_sets(demo_defaults(), items)
    except ConfigError as exc:
        return ("refused", exc)
    return ("ok", None)


def _product(parser: str, error: str):
    module, func = parser.rsplit(".", 1)
    emod, ecls = error.rsplit(".", 1)

    def check(data: bytes, name: str):
        import importlib

        fn = getattr(importlib.import_module(module), func)
        err = getattr(importlib.import_module(emod), ecls)
        try:
            fn(data, name)
        except err as exc:
            assert str(exc), f"{ecls} without a message"
            line = getattr(exc, "line", None)
            assert line is None or _line_ok(line, data), f"{ecls} line {line!r} outside the file: {exc}"
            return ("refused", exc)
        return ("ok", None)
    return check


def topo_check(data: bytes, name: str):
    from pipeline.ingest.base import IngestError
    from pipeline.topography import parse_esri_ascii

    try:
        parse_esri_ascii(data.decode("utf-8", "replace"), name)
    except IngestError as exc:
        assert exc.file == name and _line_ok(exc.line, data), repr(exc)
        return ("refused", exc)
    return ("ok", None)


# ------------------------------------------------------------------------------------------ seeds
def _files(*specs):
    """Seeds from (relative path, n_head, n_tail) — n_head None keeps the whole file."""
    def seeds():
        out = []
        for rel, nh, nt in specs:
            d = _read(rel)
            out.append((Path(rel).name, d if nh is None else head_slice(d, nh, nt)))
        return out
    return seeds


def _iss_xml():
    d = _read("ephemeris/oem/ISS.OEM_J2K_EPH_2025-057.xml")
    return [("ISS.OEM_J2K_EPH_2025-057.xml", xml_slice(d, b"stateVector", 40, b"</data>")),
            ("OEMExample3.xml", _earth(_read("ephemeris/oem/OEMExample3.xml")))]


def _earth(d: bytes) -> bytes:
    """The CCSDS example files describe a Mars-centred orbit, refused by design: re-centre them on Earth
    so that mutations reach the data lines (the unmodified refusal is tested in test_ingest_oem)."""
    return d.replace(b"MARS BARYCENTER", b"EARTH")


def _cssi():
    ls = _read("flux/SW-Last5Years.txt").split(b"\n")
    keep = ls[:17 + 100] + ls[2024:]   # header, 100 observed days, then the END OBSERVED/predicted blocks
    return [("SW-Last5Years.txt", b"\n".join(keep).replace(b"NUM_OBSERVED_POINTS 2007", b"NUM_OBSERVED_POINTS 100"))]


def _eigen():
    ls = _read("gravity/eigen-6s-truncated").split(b"\n")
    k = next(i for i in range(220, len(ls)) if ls[i].startswith(b"gfct"))  # cut at a record group boundary
    return [("eigen-6s-truncated", b"\n".join(ls[:k]) + b"\n")]


def kml_slice(d: bytes, n_vertices: int = 200, n_folders: int = 4) -> bytes:
    """An RGT KML cut to its first ``n_vertices`` LineString vertices and first ``n_folders`` time-tag
    folders (one a minute, so 200 one-second vertices carry 4 tags), closing tags kept."""
    a = d.index(b"<coordinates>") + len(b"<coordinates>")
    b = d.index(b"</coordinates>", a)
    d = d[:a] + b" ".join(d[a:b].split()[:n_vertices]) + d[b:]
    i = -1
    for _ in range(n_folders):
        i = d.index(b"</Folder>", i + 1)
    k = d.rindex(b"</Folder>")
    return d[:i] + d[k:]


def _kml():
    d = _read("reftrack/IS2_RGT_0001_cycle33_12-Sep-2026.kml")
    return [("IS2_RGT_0001_cycle33_12-Sep-2026.kml", kml_slice(d))]


@lru_cache(maxsize=1)
def _reftrack_csv():
    from pipeline.ingest import kml_rgt
    from pipeline.ingest.base import SourceFile
    from pipeline.ingest.reftrack_csv import write_csv

    d = _read("reftrack/IS2_RGT_0001_cycle33_12-Sep-2026.kml")
    t = kml_rgt.parse(d, SourceFile("x.kml", "x.kml", "0" * 64)).tables["reference_track"]
    t = t.slice(0, 400)
    text = write_csv(t.column("track_id").to_numpy(), t.column("lat_deg").to_numpy(),
                     t.column("lon_deg").to_numpy(), t.column("h_m").to_numpy(),
                     t.column("epoch_utc").to_numpy(zero_copy_only=False).astype("datetime64[ns]"),
                     comments=["from IS2_RGT_0001_cycle33_12-Sep-2026.kml (first 400 vertices)"])
    return [("rgt0001_head.csv", text if isinstance(text, bytes) else text.encode())]


TARGETS_TEXT = (b"# target-of-opportunity requests (fuzz seed)\n"
                b"name,lat_deg,lon_deg,h_m,earliest_utc,latest_utc\n"
                b"Summit,72.5796,-38.4592,3216.0,2025-10-01T00:00:00Z,2025-10-02T00:00:00Z\n"
                b"Dome_C,-75.0997,123.3325,3233.0,2025-10-01T06:00:00Z,2025-10-01T18:00:00Z\n"
                b"# a comment line\n"
                b"Lake_Vostok,-77.5,106.0,3488.0,2025-10-01T00:00:00Z,2025-10-03T00:00:00Z\n")

TOPO_TEXT = (b"ncols 4\nnrows 3\nxllcorner -10.0\nyllcorner 40.0\ncellsize 0.5\nNODATA_value -9999\n"
             b"10 20 30 40\n15 25 -9999 45\n12.5 22.5 32.5 42.5\n")


@lru_cache(maxsize=1)
def _products():
    """Load/AEM/OPM texts written by the project's writers (as in their own tests), real-like values."""
    import numpy as np

    from ops import polyfit as pf
    from ops import timescales as ts
    from products.ccsds.aem import write_aem
    from products.ccsds.opm import OPM, OPMManeuver, write_opm
    from products.uplink.maneuver import write_maneuver_load
    from products.uplink.quaternion import write_quaternion_load
    from products.uplink.roll import write_roll_load

    t0, _ = ts.utc_day_bounds_tt_s("2025-10-01")
    t = t0 + np.arange(0.0, 3 * 4320.0, 1.0)
    roll = 30.0 * np.sin(2 * np.pi * (t - t0) / 5900.0) + 2.0 * np.cos(2 * np.pi * (t - t0) / 700.0)
    segs = pf.fit_fixed(t, roll, t0, t0 + 3 * 4320.0, 4320.0, 7)
    ep0 = np.datetime64("2025-10-01T00:00:00", "ns")
    roll_txt = write_roll_load(segs, mission="RGTOPS-DEMO", spacecraft="L99", load_id="ROLL-20251001",
                               creation_utc=np.datetime64("2025-09-30T20:00:00", "ns"))
    n = 40
    ang = np.linspace(0, 0.3, n)
    q = np.stack([np.sin(ang / 2), 0 * ang, 0 * ang, np.cos(ang / 2)], 1)
    ep = ep0 + np.arange(n) * np.timedelta64(10, "s")
    quat_txt = write_quaternion_load(ep, q, ["nominal"] * (n - 5) + ["target"] * 5, mission="RGTOPS-DEMO",
                                     spacecraft="L99", load_id="Q20251001", creation_utc=ep0)
    aem_txt = write_aem(ep, q, object_name="RGTOPS-DEMO", object_id="L99", version="2.0",
                        creation_utc=np.datetime64("2025-09-30T12:00:00"), comments=["fuzz seed"])
    burns = [{"maneuver_id": "M001", "ignition_utc": ep0 + np.timedelta64(3600, "s"), "burn_s": 12.5,
              "dv_r_mps": 0.0, "dv_t_mps": 0.0123456789, "dv_n_mps": 0.0, "arg_lat_deg": 90.0,
              "fuel_kg": 0.025, "mass_before_kg": 970.0},
             {"maneuver_id": "M001", "ignition_utc": ep0 + np.timedelta64(6600, "s"), "burn_s": 12.4,
              "dv_r_mps": 0.0, "dv_t_mps": 0.0122, "dv_n_mps": -1e-6, "arg_lat_deg": 270.0,
              "fuel_kg": 0.0249, "mass_before_kg": 969.975}]
    man_txt = write_maneuver_load("RGTOPS-DEMO", "L99", "MAN-20251001", "2025-09-30T12:00:00", burns, 4.45)
    opm_txt = write_opm(OPM(
        object_name="RGTOPS-DEMO", object_id="L99", epoch_utc=np.datetime64("2025-10-01T00:00:00.123456", "ns"),
        r_m=(6778137.0123456789, -1234.5678901, 0.25), v_mps=(-1.5e-3, 1044.7, 7541.123456789012),
        creation_utc=np.datetime64("2025-09-30T12:00:00", "ns"), mass_kg=970.0, drag_area_m2=4.0, drag_coeff=2.2,
        maneuvers=[OPMManeuver(np.datetime64("2025-10-02T01:02:03.250000", "ns"), 12.345, -0.0123, "RTN",
                               (0.0, 0.1234567890123, 0.0), ["burn 1 of M001"])],
        comments=["rgtops maneuver plan"]))
    enc = (lambda s: s if isinstance(s, bytes) else s.encode())
    return {"roll": enc(roll_txt), "quat": enc(quat_txt), "aem": enc(aem_txt), "man": enc(man_txt),
            "opm": enc(opm_txt)}


def _prod_seed(key, name):
    return lambda: [(name, _products()[key])]


def _toml_seeds():
    from pipeline.config import DEMO_PATH

    demo = DEMO_PATH.read_bytes()
    small = (b"[mission]\nname = \"FUZZ\"\ndays = 2\n\n[spacecraft]\nmass_kg = 950.5\n\n"
             b"[eop]\nallow_stale = true\n")
    return [("demo.toml", demo), ("mission.toml", small)]


def _sets_seeds():
    return [("sets.txt", b"mission.days=2\nspacecraft.mass_kg=950.5\neop.allow_stale=true\n"
                         b"mission.name=FUZZ\nfit.min_points=10")]


E = "ephemeris/"
TARGETS: dict[str, Target] = {t.name: t for t in [
    Target("sp3", _files((E + "sp3/SW_OPER_SP3ACOM_2_L47_2022001_3h.sp3", 120, 1),
                         (E + "sp3/grgja203.b08243.e08247.D_S.sp3", 120, 1),
                         (E + "sp3/ssas3a20.b18358.e19003.DG_.sp3", 120, 1),
                         (E + "sp3/ssasp501.b10170.e10181.D__.sp3", 120, 1)),
           ingest_check("sp3"), doc="SP3-c/d single-satellite LEO files"),
    Target("sp3_gnss", _files((E + "sp3/example-d-1.sp3", None, 0), (E + "sp3/esa11802.eph", 200, 1),
                              (E + "sp3/COD0MGXFIN_20181260000_01D_05M_ORB.SP3", 400, 1)),
           ingest_check("sp3", satellite="G05"), doc="SP3-a/d multi-satellite files with --satellite G05"),
    Target("oem_kvn", lambda: [(n, _earth(d)) for n, d in _files(
               (E + "oem/OEMExample1.txt", None, 0), (E + "oem/ISS.resampled.truncated.txt", None, 0),
               (E + "oem/LEO_10s.oem", 120, 0))()],
           ingest_check("oem"), doc="CCSDS OEM KVN 1.0/2.0 (segments, covariance, accelerations)"),
    Target("oem_xml", _iss_xml, ingest_check("oem"), doc="CCSDS OEM XML (NDM wrapper, units)"),
    Target("cpf", _files((E + "cpf/jason3_cpf_180613_16401.cne", 150, 1)), ingest_check("cpf"), doc="ILRS CPF v1/v2"),
    Target("csv_ephem", _files((E + "leo_gps_pod/grca_truth.csv", 150, 0)),
           ingest_check("csv_ephem", satellite="A"), doc="CSV ephemeris profiles (grace_truth)"),
    Target("rinex_obs", _files((E + "leo_gps_pod/GRCB2080.10D", 60, 0)), ingest_check("rinex_obs"),
           doc="RINEX observation files: recognised only to be refused", extra={"seed_status": "refused"}),
    Target("celestrak_csv", _files(("flux/SW-All.csv", 200, 1)), ingest_check("celestrak_sw"),
           doc="CelesTrak SW-All.csv"),
    Target("celestrak_cssi", _cssi, ingest_check("celestrak_sw"), doc="CSSI SW-Last5Years.txt (observed / daily / monthly predicted)"),
    Target("drao", _files(("flux/fluxtable.txt", 300, 1)), ingest_check("drao"), doc="DRAO fluxtable.txt"),
    Target("gfz", _files(("flux/Kp_ap_Ap_SN_F107_nowcast.txt", None, 0), ("flux/Kp_ap_Ap_SN_F107_since_2024.txt", None, 0)),
           ingest_check("gfz"), doc="GFZ Kp/ap/Ap/SN/F10.7"),
    Target("msafe", _files(("flux/Jan2011F10.txt", None, 0)), ingest_check("msafe"), doc="MSAFE monthly F10.7"),
    Target("jb2008", _files(("flux/SOLFSMY_trunc.txt", 80, 1), ("flux/DTCFILE_trunc.TXT", 80, 1)),
           ingest_check("jb2008"), doc="SOLFSMY/DTCFILE: recognised only to be refused",
           extra={"seed_status": "refused"}),
    Target("kml", _kml, ingest_check("kml_rgt"), doc="ICESat-2 RGT KML (defusedxml)"),
    Target("reftrack_csv", _reftrack_csv, ingest_check("reftrack_csv"), doc="reference-track CSV v1"),
    Target("targets", lambda: [("targets.csv", TARGETS_TEXT)], targets_check, doc="target-of-opportunity requests"),
    Target("gravity_gfc", lambda: _files(("gravity/JGM3.gfc", 160, 1), ("gravity/EGM2008_120.gfc", 160, 1))()
           + _eigen(),
           _gravity("gfc"), doc="ICGEM .gfc (static and time-variable terms)"),
    Target("gravity_egm", _files(("gravity/EGM96-truncated-21x21", None, 0)), _gravity("egm"), doc="NGA EGM ASCII"),
    Target("mission_toml", _toml_seeds, toml_check, doc="mission TOML (--mission)"),
    Target("mission_set", _sets_seeds, sets_check, doc="--set section.key=value"),
    Target("uplink_load", _prod_seed("roll", "ROLL-20251001.load"),
           _product("products.uplink.format.parse_load", "products.uplink.format.LoadFormatError"),
           doc="uplink load container (header, columns, records, CRC32)", extra={"recrc": True}),
    Target("roll_load", _prod_seed("roll", "ROLL-20251001.load"),
           _product("products.uplink.roll.parse_roll_load", "products.uplink.format.LoadFormatError"),
           doc="ROLL_POLYNOMIAL_SET load", extra={"recrc": True}),
    Target("quaternion_load", _prod_seed("quat", "Q20251001.load"),
           _product("products.uplink.quaternion.parse_quaternion_load", "products.uplink.format.LoadFormatError"),
           doc="QUATERNION_TABLE load", extra={"recrc": True}),
    Target("maneuver_load", _prod_seed("man", "MAN-20251001.load"),
           _product("products.uplink.maneuver.parse_maneuver_load", "products.uplink.format.LoadFormatError"),
           doc="MANEUVER_COMMANDS load", extra={"recrc": True}),
    Target("aem", _prod_seed("aem", "attitude.aem"),
           _product("products.ccsds.aem.parse_aem", "products.ccsds.aem.AemFormatError"), doc="CCSDS AEM KVN"),
    Target("opm", _prod_seed("opm", "maneuver.opm"),
           _product("products.ccsds.opm.parse_opm", "products.ccsds.opm.OPMError"), doc="CCSDS OPM KVN"),
    Target("topography", lambda: [("grid.asc", TOPO_TEXT)], topo_check, doc="ESRI ASCII topography grid"),
    Target("detect_any", lambda: [(n, _earth(d)) for n, d in _files(
                                                             (E + "sp3/ssas3a20.b18358.e19003.DG_.sp3", 60, 1),
                                                             (E + "oem/OEMExample1.txt", None, 0),
                                                             ("flux/Jan2011F10.txt", None, 0),
                                                             ("flux/Kp_ap_Ap_SN_F107_nowcast.txt", None, 0))()],
           detect_check, doc="content detection then the detected parser (cross-format mutations)"),
]}


def recrc(data: bytes) -> bytes:
    """Recompute a load's CRC32 trailer after a mutation, so mutations reach the field checks."""
    import zlib

    k = data.rfind(b"CRC32 ")
    if k < 0:
        return data
    return data[:k] + b"CRC32 %08x\n" % (zlib.crc32(data[:k]) & 0xFFFFFFFF)
