"""The uplink load format family: the generic line-oriented text format and each load type's columns.

Every uplink load (roll polynomial set, quaternion table, maneuver commands) is one ASCII text file,
lines terminated by LF (``\\n``, no CR, no tabs, no trailing spaces), written and parsed by
``products/uplink/format.py`` from the definitions in this module. Layout, line by line::

    FORMAT RGTOPS-UPLINK-1
    MISSION <token>
    SPACECRAFT <token>
    LOAD_TYPE <load type name, one of LOAD_TYPES>
    LOAD_ID <token>
    CREATION_UTC YYYY-MM-DDTHH:MM:SS.ffffffZ
    VALID_FROM_UTC YYYY-MM-DDTHH:MM:SS.ffffffZ
    VALID_TO_UTC YYYY-MM-DDTHH:MM:SS.ffffffZ
    RECORD_COUNT <n>
    COLUMNS <name>:<unit>:<kind> <name>:<unit>:<kind> ...
    REC <field> <field> ...          (n lines, one field per column, single spaces)
    CRC32 <8 lowercase hex digits>

A ``<token>`` is 1-64 printable ASCII characters without spaces (``[!-~]``). Field kinds (the exact
decimal text; no locale, no thousands separators, no ``nan``/``inf``):

- ``int``      — canonical decimal integer ``-?(0|[1-9][0-9]*)``;
- ``fixedN``   — fixed point with exactly N decimals, sign only when negative (``-12.500``), Python
  ``format(x, ".Nf")``;
- ``sciN``     — scientific with a sign, one leading digit, exactly N decimals and a signed exponent of
  at least two digits (``+1.2345678901234567E-03``), Python ``format(x, "+.NE")``; ``sci16`` carries
  17 significant digits, so every float64 round-trips exactly;
- ``utc``      — UTC instant ``YYYY-MM-DDTHH:MM:SS.ffffffZ`` (microseconds, always 6 decimals);
- ``str``      — a token as above.

The trailer is ``CRC32 xxxxxxxx``: CRC-32/ISO-HDLC (polynomial 0x04C11DB7, reflected in and out,
init 0xFFFFFFFF, xorout 0xFFFFFFFF; check value of ``b"123456789"`` is 0xCBF43926; this is
``zlib.crc32``) over every byte of the file before the trailer line, i.e. through the LF that ends the
last record. The trailer line ends with LF and nothing follows it. A CRC-32 detects every burst error
of at most 32 bits, so any single changed byte (character) is detected.

Load types register their columns here with :func:`register_load_type`: a fixed list of columns,
optionally followed by a *repeated* column (``c{k}_arcsec`` for k = 0..m-1, with ``min_repeat`` ≤ m ≤
``max_repeat``) for loads whose record width is chosen per load (the polynomial coefficient count).
The parser checks a load's COLUMNS line against its registered type.

Defined here: ``ROLL_POLYNOMIAL_SET`` (pointing). ``QUATERNION_TABLE`` (attitude) and
``MANEUVER_COMMANDS`` (maneuvers) are added below by their owners with the same call.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

FORMAT_LINE = "FORMAT RGTOPS-UPLINK-1"
HEADER_KEYS = ("MISSION", "SPACECRAFT", "LOAD_TYPE", "LOAD_ID", "CREATION_UTC", "VALID_FROM_UTC",
               "VALID_TO_UTC", "RECORD_COUNT")
CRC_NAME = "CRC-32/ISO-HDLC"          # poly 0x04C11DB7 reflected, init/xorout 0xFFFFFFFF (zlib.crc32)
CRC_POLY = 0x04C11DB7
CRC_CHECK_123456789 = 0xCBF43926

TOKEN_RE = re.compile(r"[!-~]{1,64}")
_KIND_RE = re.compile(r"^(int|utc|str|fixed(\d{1,2})|sci(\d{1,2}))$")


@dataclass(frozen=True)
class LoadColumn:
    """One record field: ``name`` carries its unit suffix (``duration_s``, ``c0_arcsec``), ``unit`` repeats
    it (``1`` when unitless, ``UTC`` for instants), ``kind`` is one of the field kinds above."""

    name: str
    unit: str
    kind: str
    doc: str = ""

    def __post_init__(self):
        if not _KIND_RE.match(self.kind):
            raise ValueError(f"column {self.name!r}: unknown kind {self.kind!r} (int, utc, str, fixedN, sciN)")
        for what, v in (("name", self.name), ("unit", self.unit)):
            if not v or ":" in v or not TOKEN_RE.fullmatch(v):
                raise ValueError(f"column {self.name!r}: {what} {v!r} must be a token without ':'")

    @property
    def spec(self) -> str:
        """The ``name:unit:kind`` text of the COLUMNS line."""
        return f"{self.name}:{self.unit}:{self.kind}"

    @property
    def decimals(self) -> int | None:
        m = _KIND_RE.match(self.kind)
        return int(m.group(2) or m.group(3)) if (m.group(2) or m.group(3)) else None

    @property
    def base_kind(self) -> str:
        return re.sub(r"\d+$", "", self.kind)


@dataclass(frozen=True)
class LoadHeader:
    """The header of one load. Instants are UTC labels (``numpy.datetime64``, or ISO 8601 text with Z);
    the record count is not part of it (the writer counts the records)."""

    mission: str
    spacecraft: str
    load_type: str
    load_id: str
    creation_utc: np.datetime64
    valid_from_utc: np.datetime64
    valid_to_utc: np.datetime64


@dataclass(frozen=True)
class LoadType:
    name: str
    columns: tuple[LoadColumn, ...]
    repeat: LoadColumn | None = None      # name/unit may contain "{k}" (0-based index)
    min_repeat: int = 0
    max_repeat: int = 0
    doc: str = ""

    def columns_for(self, n_repeat: int = 0) -> list[LoadColumn]:
        """The full column list for ``n_repeat`` repeated columns."""
        if self.repeat is None:
            if n_repeat:
                raise ValueError(f"load type {self.name} has no repeated column")
            return list(self.columns)
        if not self.min_repeat <= n_repeat <= self.max_repeat:
            raise ValueError(f"load type {self.name}: {n_repeat} repeated columns outside "
                             f"[{self.min_repeat}, {self.max_repeat}]")
        rep = [LoadColumn(self.repeat.name.format(k=k), self.repeat.unit.format(k=k), self.repeat.kind,
                          self.repeat.doc) for k in range(n_repeat)]
        return list(self.columns) + rep

    def check_columns(self, columns: list[LoadColumn]) -> str | None:
        """None when ``columns`` is a valid column list of this type, else the reason."""
        n_fixed = len(self.columns)
        if [c.spec for c in columns[:n_fixed]] != [c.spec for c in self.columns]:
            return (f"columns of {self.name} must start with "
                    f"{' '.join(c.spec for c in self.columns)}")
        n_rep = len(columns) - n_fixed
        try:
            expected = self.columns_for(n_rep)
        except ValueError as exc:
            return str(exc)
        if [c.spec for c in columns] != [c.spec for c in expected]:
            return f"columns of {self.name} must be {' '.join(c.spec for c in expected)}"
        return None


LOAD_TYPES: dict[str, LoadType] = {}


def register_load_type(name: str, columns: list[LoadColumn], *, repeat: LoadColumn | None = None,
                       min_repeat: int = 0, max_repeat: int = 0, doc: str = "") -> LoadType:
    """Declare a load type (its name is the LOAD_TYPE header value)."""
    if not re.fullmatch(r"[A-Z][A-Z0-9_]{0,63}", name):
        raise ValueError(f"load type name {name!r} must be upper-case [A-Z0-9_]")
    lt = LoadType(name, tuple(columns), repeat, min_repeat, max_repeat, doc)
    LOAD_TYPES[name] = lt
    return lt


def load_type(name: str) -> LoadType:
    if name not in LOAD_TYPES:
        raise KeyError(f"unknown load type {name!r}; known: {', '.join(sorted(LOAD_TYPES))}")
    return LOAD_TYPES[name]


# ---------------------------------------------------------------------------------------------------
# Roll polynomial set (pointing; GLAS memo "polynomial" section: consecutive time-tagged segments).
# One record per segment. Roll over the segment [start, start + duration):
#   tau = 2 (t - start) / duration - 1 in [-1, 1]  (t in continuous seconds; UTC instants are converted
#   through TT so a leap second inside a segment is handled), and
#   roll_arcsec(t) = sum_k c_k T_k(tau)   for basis CHEBYSHEV (T_k the Chebyshev polynomials)
#   roll_arcsec(t) = sum_k c_k tau^k      for basis POWER_TAU.
# Coefficients beyond ``order`` are written as zero; the load's width is the largest order + 1.
ROLL_POLYNOMIAL_SET = register_load_type(
    "ROLL_POLYNOMIAL_SET",
    [LoadColumn("segment", "1", "int", "segment number, 0-based, consecutive"),
     LoadColumn("start_utc", "UTC", "utc", "segment start (time tag)"),
     LoadColumn("duration_s", "s", "fixed6", "segment length in SI seconds"),
     LoadColumn("order", "1", "int", "polynomial order (degree)"),
     LoadColumn("basis", "1", "str", "CHEBYSHEV or POWER_TAU, in tau = 2 (t - start)/duration - 1")],
    repeat=LoadColumn("c{k}_arcsec", "arcsec", "sci16", "coefficient of degree k (arcsec)"),
    min_repeat=1, max_repeat=32,
    doc="Piecewise polynomial roll angle (arcsec, positive tilts the boresight toward -Y_o).")

# Quaternion table (attitude; GLAS memo "Pointing at Targets of Opportunity" step 5): one record per
# commanded epoch, q = q_B_GCRF scalar last (DESIGN.md "Quaternions"), q_w >= 0. Between records the
# on-board controller interpolates by SLERP; the writer keeps every target/slew epoch and nominal epochs
# every [attitude] load_step_s (products/uplink/quaternion.py).
QUATERNION_TABLE = register_load_type(
    "QUATERNION_TABLE",
    [LoadColumn("epoch_utc", "UTC", "utc", "commanded epoch"),
     LoadColumn("q_x", "1", "sci16", "q_B_GCRF vector part x"),
     LoadColumn("q_y", "1", "sci16", "q_B_GCRF vector part y"),
     LoadColumn("q_z", "1", "sci16", "q_B_GCRF vector part z"),
     LoadColumn("q_w", "1", "sci16", "q_B_GCRF scalar part (>= 0)"),
     LoadColumn("mode", "1", "str", "nominal | target | slew | no_roll")],
    doc="Command quaternions GCRF -> body (scalar last), SLERP between records.")
# ---------------------------------------------------------------------------------------------------
# Maneuver commands (maneuvers; ops/maneuvers.py, products/uplink/maneuver.py). One record per burn, in
# ignition order. The thruster fires from ignition_utc for duration_s (a finite burn centred on the
# planned impulse epoch); dv_*_mps is the impulsive velocity change in the local orbital frame named by
# ``frame`` (RTN: R radial out, T transverse along-track in the orbit plane, N along the orbit normal).
MANEUVER_COMMANDS = register_load_type(
    "MANEUVER_COMMANDS",
    [LoadColumn("burn", "1", "int", "burn number in the load, 1-based, consecutive"),
     LoadColumn("maneuver_id", "1", "str", "maneuver the burn belongs to"),
     LoadColumn("ignition_utc", "UTC", "utc", "thruster on (UTC)"),
     LoadColumn("duration_s", "s", "fixed3", "burn duration, SI seconds (Lee et al. 1997 eq. 34)"),
     LoadColumn("frame", "1", "str", "local orbital frame of the dv components: RTN"),
     LoadColumn("dv_r_mps", "m/s", "sci16", "velocity change, radial"),
     LoadColumn("dv_t_mps", "m/s", "sci16", "velocity change, transverse"),
     LoadColumn("dv_n_mps", "m/s", "sci16", "velocity change, normal"),
     LoadColumn("arg_lat_deg", "deg", "fixed6", "argument of latitude at the impulse epoch"),
     LoadColumn("thrust_n", "N", "fixed4", "commanded thrust"),
     LoadColumn("fuel_kg", "kg", "fixed6", "planned propellant (eq. 33)")],
    doc="Orbit maneuver burns (Lee et al. 1997 planner, TMLA Hohmann pairs).")
