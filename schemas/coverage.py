"""``coverage_crossings`` and ``coverage_summary``: equator coverage of a cycle of node crossings
(TMLA 1992 section 5, Figures 11-12; computed by ``ops.coverage.equator_coverage``).

Distances are along the equator on the TMLA sphere (Rₑ = 6378.14 km, TMLA eq. 3); longitudes ITRF,
east positive, [-180, 180).
"""
import pyarrow as pa

from schemas.base import BOOL, F64, I64, STR, TS_UTC, col, table

COVERAGE_CROSSINGS = table("coverage_crossings", 1, [
    col("date", STR, doc="UTC day of the coverage run (YYYY-MM-DD)"),
    col("satellite", STR, doc="object id"),
    col("epoch_utc", TS_UTC, "s", scale="UTC", doc="node crossing epoch"),
    col("direction", STR, doc="ascending | descending"),
    col("lon_deg", F64, frame="ITRF", doc="node longitude, east positive"),
    col("rank", I64, doc="position in longitude order (0 = westmost)"),
    col("spacing_km", F64, doc="distance to the next crossing east along the equator (wraps)"),
    col("gap_km", F64, doc="spacing − swath where positive, else 0"),
    col("overlap_km", F64, doc="swath − spacing where positive, else 0"),
], partition="date", doc="The crossings counted in a coverage report, sorted by longitude, with the "
                         "spacing to the eastern neighbour and the gap or overlap for the swath.")

COVERAGE_SUMMARY = table("coverage_summary", 1, [
    col("date", STR, doc="UTC day of the coverage run"),
    col("satellite", STR),
    col("first_epoch_utc", TS_UTC, "s", scale="UTC", doc="first crossing counted"),
    col("last_epoch_utc", TS_UTC, "s", scale="UTC", doc="last crossing counted"),
    col("n_crossings", I64, doc="crossings counted (ascending + descending)"),
    col("n_min_crossings", I64, doc="theoretical minimum for the spacing, 2πRₑ/(swath − overlap)"),
    col("complete_cycle", BOOL, doc="n_crossings ≥ n_min_crossings"),
    col("swath_km", F64),
    col("coverage_percent", F64, doc="percent of the equator inside a swath (TMLA section 5)"),
    col("uncovered_km", F64, doc="sum of the gaps"),
    col("n_gaps", I64),
    col("gap_mean_km", F64),
    col("gap_max_km", F64),
    col("overlap_total_km", F64),
    col("overlap_mean_km", F64),
    col("spacing_mean_km", F64),
    col("spacing_min_km", F64),
    col("spacing_max_km", F64),
    col("spacing_std_km", F64),
    col("histogram_bin_km", F64, doc="spacing histogram bin width (TMLA Figure 11: 0.1 km)"),
    col("histogram_counts", pa.list_(pa.int64()), doc="counts per bin, bin k = [k, k+1)·bin"),
], partition="date", doc="One row per coverage run: equator coverage statistics of the crossings counted.")
