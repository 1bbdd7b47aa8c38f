"""Reference data a run relies on — EOP, leap seconds, space weather — assessed for one batch date.

:func:`assess` looks at the span a day's products cover, ``[D - 1, D + prediction.days)`` UTC (the fit
day before D through the end of the prediction), and returns :class:`RefDataAssessment` with one warning
per stale item, or raises :class:`StaleReferenceError` when the policy refuses the run:

- **EOP** (``ops.eop.EOPTable.assess``, policy in ``ops/eop.py``): epochs past the last *observed* row →
  warning "IERS predictions used"; past the table end → warning "extrapolated"; more than
  ``eop.max_age_days`` past the last observed row → refused unless ``eop.allow_stale`` (mission config) or
  ``--set eop.allow_stale=true``.
- **Leap seconds** (``ops.timescales.leap_second_table().expires``): a span reaching past the file's
  expiry date → warning (TAI-UTC after it is assumed unchanged; an announced leap second would be missed,
  1 s of UTC). An expiry within 30 days of D → warning to update astropy-iers-data.
- **Space weather** (a :class:`ops.spaceweather.SpaceWeatherSeries`): no *observed* value for the fit day
  D - 1 → warning naming the last observed day (the propagation then uses predicted or extrapolated
  indices; the prediction stage's ``space_weather_note`` counts them).

Stages append ``warnings`` to their ``StageResult`` (recorded in ``runs.warnings_json`` and shown on the
daily HTML page).
"""
from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass, field

import numpy as np

from ops import eop as eopmod
from ops import timescales as ts


# the tables assessed (module-level so that tests can substitute an older table without touching the
# ones the frames and time scales use)
_eop_table = eopmod.load_eop
_leap_table = ts.leap_second_table


class StaleReferenceError(RuntimeError):
    """The run is refused: reference data too old for the requested epochs (message says what to do)."""


@dataclass
class RefDataAssessment:
    warnings: list[str] = field(default_factory=list)
    eop_status: str = "observed"          # observed | predicted | extrapolated
    leap_seconds_expire: str | None = None
    space_weather_last_observed: str | None = None


def _mjd(day: _dt.date) -> float:
    return float(ts.mjd_from_labels(np.array([np.datetime64(day.isoformat(), "ns")]))[0])


def assess(date: str, cfg: dict, *, space_weather=None, eop_table=None, leap_table=None,
           span_days: float | None = None) -> RefDataAssessment:
    """Assess EOP, leap seconds and space weather for batch date ``date`` (YYYY-MM-DD); see module doc."""
    d = _dt.date.fromisoformat(date)
    days = float(span_days if span_days is not None else cfg.get("prediction", {}).get("days", 1.0))
    first, last = d - _dt.timedelta(days=1), d + _dt.timedelta(days=max(days, 1.0))
    out = RefDataAssessment()
    # EOP
    table = eop_table if eop_table is not None else _eop_table()
    e = cfg.get("eop", {})
    try:
        a = table.assess(_mjd(first), _mjd(last), max_age_days=float(e.get("max_age_days", 60.0)),
                         allow_stale=bool(e.get("allow_stale", False)))
    except eopmod.StaleEOPError as exc:
        raise StaleReferenceError(f"{exc} (or set eop.allow_stale = true in the mission file / "
                                  "--set eop.allow_stale=true)") from None
    out.eop_status = a.status
    out.warnings += a.warnings
    # leap seconds
    leap = leap_table if leap_table is not None else _leap_table()
    if leap.expires is not None:
        out.leap_seconds_expire = leap.expires.isoformat()
        if last > leap.expires:
            out.warnings.append(
                f"leap seconds: table {leap.source.rsplit('/', 1)[-1]} expired on {leap.expires} (epochs reach "
                f"{last}); TAI-UTC assumed unchanged after it, a leap second announced since would be missed "
                "(1 s of UTC): update astropy-iers-data")
        elif (leap.expires - d).days <= 30:
            out.warnings.append(f"leap seconds: table expires on {leap.expires}, within 30 days of {d}: "
                                "update astropy-iers-data")
    # space weather
    sw = space_weather
    if sw is not None and not getattr(sw, "is_constant", False):
        from ops.spaceweather import STATUS_ORDER

        obs = np.flatnonzero(np.asarray(sw.status_code) == STATUS_ORDER.index("observed"))
        last_obs = None if obs.size == 0 else _dt.date(1858, 11, 17) + _dt.timedelta(days=int(sw.mjd0 + obs[-1]))
        out.space_weather_last_observed = None if last_obs is None else last_obs.isoformat()
        if last_obs is None or last_obs < first:
            out.warnings.append(
                f"space weather: no observed values for {first} (the fit day of {d}); last observed day "
                f"{last_obs or 'none'}: predicted or extrapolated F10.7/ap used for the drag")
    return out
