"""Stale or missing reference data: EOP past its table, leap-second table expiry, space weather without
observed values for the run date. Each gives the documented warning or refusal (``pipeline/refdata.py``,
policy of ``ops/eop.py``), recorded in ``runs.warnings_json`` by the prediction stage and shown on the
daily HTML page.

The unit tests use the real tables shipped by astropy-iers-data with their *dates* moved (an older
"last observed" row, an earlier expiry), so the thresholds are checked against the same code paths a
stale installation would take."""
from __future__ import annotations

import dataclasses
import datetime as dt
import json
import shutil

import numpy as np
import pyarrow as pa
import pytest

from ops import eop as eopmod
from ops import timescales as ts
from pipeline import config as cfgmod
from pipeline import refdata


def _mjd(day: str) -> float:
    return float(ts.mjd_from_labels(np.array([np.datetime64(day, "ns")]))[0])


def _eop_observed_until(day: str, table_end: str | None = None):
    """The real EOP table, its observations ending on ``day`` (and the table cut at ``table_end``)."""
    t = eopmod.load_eop()
    t = dataclasses.replace(t, observed_end_mjd=_mjd(day))
    if table_end:
        k = int(np.searchsorted(t.mjd, _mjd(table_end), side="right"))
        t = dataclasses.replace(t, **{f.name: getattr(t, f.name)[:k] for f in dataclasses.fields(t)
                                      if isinstance(getattr(t, f.name), np.ndarray)})
    return t


CFG = cfgmod.load_mission()   # prediction.days from the demo; eop.max_age_days = 60, allow_stale = false
DATE = "2025-10-01"


def test_fresh_tables_give_no_warning():
    a = refdata.assess(DATE, CFG, eop_table=_eop_observed_until("2025-12-01"))
    assert a.eop_status == "observed" and not [w for w in a.warnings if w.startswith("EOP")], a.warnings


def test_eop_predicted_warns_with_the_age():
    a = refdata.assess(DATE, CFG, eop_table=_eop_observed_until("2025-09-20"))
    [w] = [w for w in a.warnings if w.startswith("EOP")]
    last = dt.date(2025, 10, 1) + dt.timedelta(days=max(float(CFG["prediction"]["days"]), 1.0))
    age = (last - dt.date(2025, 9, 20)).days
    assert a.eop_status == "predicted" and f"{age:.1f} d past the last observed row" in w, w
    print(w)


def test_eop_past_the_table_end_is_extrapolated_when_allowed():
    tab = _eop_observed_until("2025-07-15", table_end="2025-09-25")
    with pytest.raises(refdata.StaleReferenceError, match="allow_stale"):
        refdata.assess(DATE, CFG, eop_table=tab)            # > 60 days past observations → refused
    cfg = cfgmod.load_mission(None, ["eop.allow_stale=true"])
    a = refdata.assess(DATE, cfg, eop_table=tab)
    assert a.eop_status == "extrapolated"
    assert any("IERS predictions used" in w for w in a.warnings)
    assert any("pass the end of the table" in w and "UT1 continued with the last LOD" in w for w in a.warnings)


@pytest.mark.parametrize("observed_until, refused", [("2025-08-05", False), ("2025-07-20", True)])
def test_eop_refusal_threshold_is_max_age_days(observed_until, refused):
    """60 days (eop.max_age_days) between the last observed row and the last epoch of the span."""
    last = dt.date(2025, 10, 1) + dt.timedelta(days=max(float(CFG["prediction"]["days"]), 1.0))
    age = (last - dt.date.fromisoformat(observed_until)).days
    assert (age > 60) == refused, age  # the two cases straddle the limit
    tab = _eop_observed_until(observed_until)
    if refused:
        with pytest.raises(refdata.StaleReferenceError) as ei:
            refdata.assess(DATE, CFG, eop_table=tab)
        assert f"{age:.0f} d before the requested epochs (limit 60 d)" in str(ei.value)
        cfg = cfgmod.load_mission(None, ["eop.max_age_days=120.0"])
        assert refdata.assess(DATE, cfg, eop_table=tab).eop_status == "predicted"
    else:
        assert refdata.assess(DATE, CFG, eop_table=tab).eop_status == "predicted"


def test_leap_second_table_expiry():
    real = ts.leap_second_table()
    expired = dataclasses.replace(real, expires=dt.date(2025, 6, 28))
    a = refdata.assess(DATE, CFG, leap_table=expired, eop_table=_eop_observed_until("2025-12-01"))
    [w] = [w for w in a.warnings if w.startswith("leap seconds")]
    assert "expired on 2025-06-28" in w and "update astropy-iers-data" in w
    soon = dataclasses.replace(real, expires=dt.date(2025, 10, 20))
    [w] = [w for w in refdata.assess(DATE, CFG, leap_table=soon, eop_table=_eop_observed_until("2025-12-01")).warnings
           if w.startswith("leap seconds")]
    assert "within 30 days" in w
    fine = dataclasses.replace(real, expires=dt.date(2026, 6, 28))
    assert not [w for w in refdata.assess(DATE, CFG, leap_table=fine, eop_table=_eop_observed_until("2025-12-01")).warnings
                if w.startswith("leap")]
    # the shipped table states an expiry date (Leap_Second.dat "File expires on ...")
    assert real.expires is not None and real.expires > dt.date(2025, 1, 1)


def _series(last_observed: str, last_row: str):
    from ops.spaceweather import SpaceWeatherSeries

    days = np.arange(np.datetime64("2025-06-01"), np.datetime64(last_row) + 1)
    n = days.size
    status = np.where(days <= np.datetime64(last_observed), "observed", "predicted_daily")
    tab = pa.table({"date_utc": pa.array(days), "status": status.tolist(), "f107_obs_sfu": np.full(n, 150.0),
                    "f107_obs_ctr81_sfu": np.full(n, 150.0), "ap_daily": np.full(n, 10.0),
                    **{f"ap_3h_{j}": np.full(n, 10.0) for j in range(1, 9)}})
    return SpaceWeatherSeries.from_table(tab)


def test_space_weather_without_observed_values_for_the_run_date():
    eop = _eop_observed_until("2025-12-01")
    ok = refdata.assess(DATE, CFG, eop_table=eop, space_weather=_series("2025-09-30", "2025-12-31"))
    assert not [w for w in ok.warnings if w.startswith("space weather")] and ok.space_weather_last_observed == "2025-09-30"
    a = refdata.assess(DATE, CFG, eop_table=eop, space_weather=_series("2025-09-25", "2025-12-31"))
    [w] = [w for w in a.warnings if w.startswith("space weather")]
    assert "no observed values for 2025-09-30" in w and "last observed day 2025-09-25" in w
    const = refdata.assess(DATE, CFG, eop_table=eop,
                           space_weather=__import__("ops.spaceweather", fromlist=["x"]).SpaceWeatherSeries.constant(150, 150, 15))
    assert not [w for w in const.warnings if w.startswith("space weather")]  # constant activity: nothing observed expected


# ------------------------------------------------------------------------- recorded in the run, on the page
def _stale_space_weather(root, last_observed: str) -> None:
    """Replace the demo's flux rows by the same rows with every day after ``last_observed`` marked
    predicted (PRD), as a CelesTrak file issued on that day would have them."""
    from pipeline.ingest.base import IngestOptions
    from pipeline.ingest.service import ingest_files
    from pipeline.warehouse import Warehouse

    wh = Warehouse(root)
    [src] = [p for p in (root / "demo_inputs").iterdir() if p.suffix == ".csv" and "SW" in p.name]
    lines = src.read_text().splitlines()
    out = [lines[0]]
    for ln in lines[1:]:
        f = ln.split(",")
        if f[0] > last_observed and f[26] == "OBS":
            f[26] = "PRD"
        out.append(",".join(f))
    for p in wh.files("space_weather"):
        wh.delete_partition("space_weather", p.parent.name[5:] if p.parent.name.startswith("date=") else None,
                            p.stem, refresh=False)
    new = root.parent / "SW-stale.csv"
    new.write_text("\n".join(out) + "\n")
    assert ingest_files(wh, [new], IngestOptions())[0].status == "accepted"


@pytest.mark.slow
def test_warnings_and_refusal_recorded_in_runs_and_shown_on_the_page(demo_ingested, tmp_path, monkeypatch):
    from pipeline import runner
    from pipeline.warehouse import Warehouse

    src, cfg, dates = demo_ingested
    root = tmp_path / "wh"
    shutil.copytree(src, root)
    d = dates[0]
    _stale_space_weather(root, "2025-09-20")
    monkeypatch.setattr(refdata, "_eop_table", lambda: _eop_observed_until("2025-09-20"))
    monkeypatch.setattr(refdata, "_leap_table",
                        lambda: dataclasses.replace(ts.leap_second_table(), expires=dt.date(2025, 6, 28)))
    stages = ["nodes", "orbit_fit", "prediction", "report"]
    outs = runner.run_batch(root, [d], cfg, stages=stages)
    by = {o.stage: o for o in outs}
    assert by["prediction"].status == "ok", by["prediction"].message
    wh = Warehouse(root)
    row = [r for r in wh.read("runs", [d]).to_pylist() if r["stage"] == "prediction"][-1]
    warns = json.loads(row["warnings_json"])
    print("prediction warnings:", *warns, sep="\n  ")
    assert any(w.startswith("EOP") and "IERS predictions used" in w for w in warns)
    assert any(w.startswith("leap seconds") and "expired on 2025-06-28" in w for w in warns)
    assert any(w.startswith("space weather: no observed values") for w in warns)
    page = (root / "reports" / d / "summary.html").read_text()
    for needle in ("IERS predictions used", "expired on 2025-06-28", "no observed values for"):
        assert needle in page, needle

    # too old: the prediction stage refuses, the page shows it failed and why
    monkeypatch.setattr(refdata, "_eop_table", lambda: _eop_observed_until("2025-06-01"))
    outs = runner.run_batch(root, [d], cfg, stages=stages, force=True)
    by = {o.stage: o for o in outs}
    assert by["prediction"].status == "failed" and "allow_stale" in by["prediction"].message, by["prediction"]
    page = (root / "reports" / d / "summary.html").read_text()
    assert "prediction" in page and "failed" in page and "allow_stale" in page
    print("refused:", by["prediction"].message)

    # the operator accepts stale EOP for this run: ok, with the warnings recorded
    cfg2 = cfgmod.load_mission(None, [f"mission.days={cfg['mission']['days']}", "eop.allow_stale=true"])
    outs = runner.run_batch(root, [d], cfg2, stages=stages)
    by = {o.stage: o for o in outs}
    assert by["prediction"].status == "ok"
    row = [r for r in Warehouse(root).read("runs", [d]).to_pylist() if r["stage"] == "prediction"][-1]
    assert any("past the last observed row" in w for w in json.loads(row["warnings_json"]))
