"""Stage ``products``: catalog every file rendered for the date, verify it, release the good ones.

Reads the files the product stages wrote to ``<warehouse>/products/<date>/``; each is re-parsed and
verified against the stored truth by its kind's verifier (:mod:`products.verify`). Writes the
``products`` table partition (path, kind, sha256, CRC, validity, verification, released) and rebuilds
``release/<date>/`` with the verified files and ``manifest.json`` (:mod:`pipeline.release`). A product
that fails verification is listed with ``released = false`` and its reason, and kept out of the release.
"""
from __future__ import annotations

import hashlib

import pyarrow as pa

from pipeline import release
from pipeline.stages.base import StageContext, StageResult
from products import verify as pv
from schemas import base as schemas

NAME = "products"
VERSION = 1
INPUTS = ["roll_polynomials", "attitude_quaternions", "maneuver_plan", "predicted_ephemeris"]
OUTPUTS = ["products"]
REQUIRES: list[str] = []  # catalog whatever was rendered, even when a product stage failed
WHOLE_DAY = True          # reads what every earlier stage of the date made (pipeline.runner._conflict)
INPUT_DAYS = {t: (0, 0) for t in INPUTS}


def _existing_inputs() -> list[str]:
    known = schemas.all_tables()
    return [t for t in INPUTS if t in known]


INPUTS = _existing_inputs()


def run(ctx: StageContext) -> StageResult:
    wh = ctx.warehouse
    folder = wh.root / "products" / ctx.date
    files = sorted(p for p in folder.glob("*") if p.is_file() and not p.name.startswith(".")
                   and pv.classify(p.name) and pv.classify(p.name)[0] != "html") if folder.exists() else []
    if not files:
        return StageResult("no_input", message=f"no rendered products in products/{ctx.date}/")
    checked = [(p, pv.verify_product(p, wh, ctx.date, ctx.config)) for p in files]
    rel = release.build_release(wh, ctx.date, ctx.satellite, checked, ctx.config) if ctx.config["products"]["release"] else None
    rows = []
    for p, ver in checked:
        rows.append(dict(date=ctx.date, satellite=ctx.satellite, kind=ver.kind,
                         path=str(p.relative_to(wh.root)), sha256=hashlib.sha256(p.read_bytes()).hexdigest(),
                         crc32=ver.crc32, valid_from_utc=None, valid_to_utc=None, verified=ver.ok,
                         verification=ver.message, released=bool(ver.ok and rel is not None)))
    out = wh.write("products", pa.Table.from_pylist(rows, schema=schemas.get("products").schema), date=ctx.date)
    bad = [f"{p.name}: {v.message}" for p, v in checked if not v.ok]
    status = "ok" if not bad else "partial"
    msg = f"{len(checked) - len(bad)}/{len(checked)} products verified and released"
    if bad:
        msg += "; refused: " + "; ".join(bad)
    return StageResult(status, rows=len(rows), message=msg, outputs=[str(out)] + ([str(rel)] if rel else []))
