"""``space_weather``: one row per (UTC day, source) with the daily solar/geomagnetic indices the density
models need (NRLMSISE-00: previous-day F10.7, 81-day centred F10.7, daily Ap and the 3-hour ap history).

Columns
-------
- ``date_utc`` (date32): the UT day the row describes. Monthly predicted rows sit on the 1st of the month.
- ``source``: the dataset, one of ``SOURCES`` (``celestrak_csv`` SW-All.csv, ``celestrak_cssi`` the CSSI
  text format, ``drao`` Penticton fluxtable.txt, ``gfz`` GFZ Kp_ap_Ap_SN_F107, ``msafe`` NASA MSFC
  monthly forecast). ``issued_utc`` is the file's own issue stamp where it has one (CSSI ``UPDATED``).
- ``status``: ``observed`` / ``interpolated`` (a gap day filled by the provider, e.g. CelesTrak ``INT``,
  CSSI Q = 2/3/4) / ``predicted_daily`` / ``predicted_monthly`` (see ``STATUSES``).
- F10.7 in solar flux units (1 sfu = 1e-22 W m^-2 Hz^-1): ``f107_obs_sfu`` as measured at Penticton,
  ``f107_adj_sfu`` adjusted to 1 AU; 81-day centred (``_ctr81``) and trailing (``_lst81``) averages as the
  file gives them (null where the source has none).
- ``ap_daily`` (Ap, unitless, 2 nT units), ``ap_3h_1`` ... ``ap_3h_8`` (ap for 00-03 ... 21-24 UT),
  ``kp_3h_1`` ... ``kp_3h_8`` (Kp; CelesTrak's ×10 integers become exact thirds: 3 → 1/3, 7 → 2/3;
  other values, e.g. predictions such as 22, are divided by 10), ``kp_sum`` (the file's sum / 10 for
  CelesTrak, the sum of the eight values for GFZ), ``cp``, ``c9``, ``sunspot_number``,
  ``bartels_rotation``.
- DRAO only: ``f107_measurement_utc`` (the time of the reading chosen as the day's value),
  ``n_measurements`` (readings that day). GFZ only: ``kp_definitive_code`` (the file's D flag: 0 Kp and
  SN preliminary, 1 Kp definitive, 2 both definitive).
- ``f107_data_type``: the provider's own code as written (``OBS``/``INT``/``PRD``/``PRM`` or ``Q=n``).
- ``flags``: ``;``-separated tokens, null when none (``flare_suspect_selected``, ``flare_suspect_other``,
  ``burst_adjusted``, ``smoothed_13month_p50`` ...). Empty fields in the file are nulls, never zeros.

Partition: ``date`` at **year** granularity — all rows of a year go to ``date=YYYY-01-01``
(:func:`partition_date`), so SW-All.csv (1957-2041) is 85 files rather than 24 888. The parsers fill
``year_start_utc`` and name it in ``ParseResult.meta["date_column"]`` (``INGEST_META``), which the
ingest service uses as the partition date.
"""
from __future__ import annotations

import datetime as _dt

from schemas.base import BOOL, DATE, F64, I32, STR, TS_UTC, col, lineage_cols, table  # noqa: F401

STATUSES = ("observed", "interpolated", "predicted_daily", "predicted_monthly")
SOURCES = ("celestrak_csv", "celestrak_cssi", "drao", "gfz", "msafe")

INGEST_META = {"date_column": {"space_weather": "year_start_utc"}}

AP_3H_COLS = [f"ap_3h_{i}" for i in range(1, 9)]
KP_3H_COLS = [f"kp_3h_{i}" for i in range(1, 9)]

SPACE_WEATHER = table("space_weather", 1, [
    col("date_utc", DATE, "day", scale="UTC", doc="UT day described (1st of month for monthly rows)",
        nullable=False),
    col("year_start_utc", DATE, "day", scale="UTC", doc="1 January of date_utc's year: the partition key",
        nullable=False),
    col("source", STR, doc="dataset: " + ", ".join(SOURCES), nullable=False),
    col("status", STR, doc="one of " + ", ".join(STATUSES), nullable=False),
    col("f107_obs_sfu", F64, "sfu", doc="observed F10.7 (at the Earth-Sun distance of the day)"),
    col("f107_adj_sfu", F64, "sfu", doc="F10.7 adjusted to 1 AU"),
    col("f107_obs_ctr81_sfu", F64, "sfu", doc="81-day centred average of observed F10.7"),
    col("f107_obs_lst81_sfu", F64, "sfu", doc="81-day trailing average of observed F10.7"),
    col("f107_adj_ctr81_sfu", F64, "sfu", doc="81-day centred average of adjusted F10.7"),
    col("f107_adj_lst81_sfu", F64, "sfu", doc="81-day trailing average of adjusted F10.7"),
    col("f107_data_type", STR, doc="provider's code as written: OBS/INT/PRD/PRM or Q=n"),
    col("ap_daily", F64, doc="daily planetary equivalent amplitude Ap"),
    *[col(c, F64, doc=f"3-hour ap, interval {i} of the UT day ({3 * i - 3:02d}-{3 * i:02d} UT)")
      for i, c in enumerate(AP_3H_COLS, 1)],
    *[col(c, F64, doc=f"3-hour Kp, interval {i} of the UT day") for i, c in enumerate(KP_3H_COLS, 1)],
    col("kp_sum", F64, doc="sum of the eight Kp values"),
    col("cp", F64, doc="daily planetary character figure Cp"),
    col("c9", I32, doc="C9 (0-9)"),
    col("sunspot_number", I32, doc="international sunspot number"),
    col("bartels_rotation", I32, doc="Bartels solar rotation number"),
    col("f107_measurement_utc", TS_UTC, scale="UTC", doc="DRAO: time of the reading used as the daily value"),
    col("n_measurements", I32, doc="DRAO: number of flux readings that day"),
    col("kp_definitive_code", I32, doc="GFZ D flag: 0 preliminary, 1 Kp definitive, 2 Kp and SN definitive"),
    col("issued_utc", TS_UTC, scale="UTC", doc="issue time of the source file where it states one"),
    col("flags", STR, doc="';'-separated quality tokens, null when none"),
    *lineage_cols(),
], partition="date", doc=__doc__.split("\n\n")[0])


def partition_date(date_utc) -> str:
    """The warehouse partition holding a row of ``date_utc``: ``YYYY-01-01`` (year granularity)."""
    if isinstance(date_utc, str):
        year = int(date_utc[:4])
    elif isinstance(date_utc, (_dt.date, _dt.datetime)):
        year = date_utc.year
    else:  # numpy datetime64
        year = int(str(date_utc)[:4])
    return f"{year:04d}-01-01"
