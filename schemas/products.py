"""``products``: every rendered file with its checksum, CRC and verification result."""
from schemas.base import BOOL, STR, TS_UTC, col, table

PRODUCTS = table("products", 1, [
    col("date", STR, doc="UTC day of the batch"),
    col("satellite", STR),
    col("kind", STR, doc="roll_load | quaternion_load | maneuver_load | oem | aem | opm | html"),
    col("path", STR, doc="path relative to the warehouse root"),
    col("sha256", STR),
    col("crc32", STR, doc="CRC-32 of an uplink load as its trailer states (loads only)"),
    col("valid_from_utc", TS_UTC, "s", scale="UTC"),
    col("valid_to_utc", TS_UTC, "s", scale="UTC"),
    col("verified", BOOL, doc="re-parsed and re-verified against the stored truth"),
    col("verification", STR, doc="what was checked and the figures (or why it failed)"),
    col("released", BOOL, doc="copied to release/DATE/"),
], partition="date", doc="Product catalog; a failed product is kept out of the release folder.")
