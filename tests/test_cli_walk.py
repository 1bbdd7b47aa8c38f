"""The CLI keeps its word (issue 20): every sub-command, found by walking the parser itself, is tried with
bad inputs, and every flag its ``--help`` shows must change what the command does.

How it stays complete: the leaves (``export ephemeris``, ``roll fit`` ...) and their flags are read from
``pipeline.cli.build_parser()``. A leaf without a cheap valid invocation in :data:`BASE`, or a shown flag
without a case in :data:`FLAG_CASES`, fails :func:`test_every_command_and_flag_has_a_case` — so a
command or flag added later must come with its case. The bad inputs are derived from each flag's
argparse action (its ``type``, ``choices``, metavar/dest naming an input or output file, ``--set``,
dates, ``--satellite``, ``--warehouse``) and appended to the leaf's base invocation.

What a bad input must give (the README's promise): exit status non-zero, exactly one line on stderr that
starts ``rgtops: error:`` and names the flag or the file, no traceback, and the files under the test's
folder unchanged (no typo becomes a warehouse, no half-written output). ``ingest`` is the documented
exception for the last point: a rejected file is recorded in the warehouse it names (ingest_log,
quarantine/), so for it only those may appear.

"Changes what the command does": a case is two invocations differing only in that flag (or its value);
their observable outcomes — exit status, stdout, stderr, files created under the test's folder with
their bytes — must differ. For the commands too slow to run twice here (demo: minutes; simulate,
campaign, roll onboard: 10-30 s a run) the pair is two refused values, which proves the value reaches
the command's own checks (the class of bug of issue 20 item 1: a flag read under the wrong name), and
the full effect is named in another test (``elsewhere``), whose existence is checked.

Everything runs in-process (``pipeline.cli.main``), on the 1-hour 10 s LEO OEM of ../shared/data, a day
of J2 states propagated from it, and a warehouse holding that day.
"""
from __future__ import annotations

import argparse
import contextlib
import hashlib
import io
import json
import os
import re
import shutil
import traceback
from pathlib import Path

import numpy as np
import pytest

from ci import require_path
from pipeline.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("RGTOPS_SHARED", ROOT.parent / "shared"))
DATA = SHARED / "data"

# ---- the cheap valid invocation of every leaf (placeholders in braces, filled by the fixture) -------
BASE = {
    "demo": ["demo", "--days", "1", "--warehouse", "{NEW}"],
    "ingest": ["ingest", "--warehouse", "{NEW}", "{OEM}"],
    "export ephemeris": ["export", "ephemeris", "--warehouse", "{WH}", "--satellite", "{SAT}"],
    "sql": ["sql", "--warehouse", "{WH}", "SELECT count(*) AS n FROM ephemeris"],
    "propagate": ["propagate", "--initial", "{STATE}", "--duration-s", "120", "--step-s", "60",
                  "--force-model", "{MODEL}"],
    "nodes": ["nodes", "--ephemeris", "{DAY}"],
    "roll profile": ["roll", "profile", "--ephemeris", "{OEM}", "--reference", "{REF}", "--step-s", "60"],
    "roll fit": ["roll", "fit", "--profile", "{PROF}"],
    "roll onboard": ["roll", "onboard", "--hours", "0.5", "--spacing-s", "60"],
    "attitude": ["attitude", "--ephemeris", "{OEM}", "--step-s", "300"],
    "plan burns": ["plan", "burns", "--mission", "{ACQ}", "--delta-sma-m", "1544"],
    "plan maintenance": ["plan", "maintenance", "--mission", "{MAINT}"],
    "plan acquisition": ["plan", "acquisition", "--mission", "{ACQ}"],
    "design repeat": ["design", "repeat", "--swath-km", "6", "--overlap-km", "0.4", "--alt-km", "300:600",
                      "--revs", "40:100", "--no-coverage"],
    "replay": ["replay", "--mission", str(ROOT / "pipeline" / "missions" / "sentinel3a.toml"), "--warehouse", "{NEW}"],
    "design rgt": ["design", "rgt", "--track", "1", "--set", "orbit.repeat_revs=29", "--set", "orbit.repeat_days=2"],
    "coverage": ["coverage", "--ephemeris", "{DAY}"],
    "simulate control": ["simulate", "control", "--mission", "{RUN8}", "--set", "control.n_orbits=20",
                         "--set", "control.flux_source=\"constant\""],
    "run": ["run", "--warehouse", "{TINY}", "--date", "2020-06-01", "--quiet"],
    "verify": ["verify", "--warehouse", "{WH}", "{REL}"],
    "campaign": ["campaign", "--spec", "{SPEC}", "--warehouse", "{NEWC}", "--workers", "0"],
}
# invocations that read an existing warehouse: a typo'd or empty --warehouse must be refused
WAREHOUSE_READERS = [BASE["export ephemeris"], BASE["sql"], BASE["run"], BASE["verify"],
                     ["nodes", "--warehouse", "{WH}", "--satellite", "{SAT}"],
                     ["coverage", "--warehouse", "{WH}", "--satellite", "{SAT}"]]
CREATORS = {"demo", "ingest", "campaign", "replay"}   # make their warehouse (DESIGN.md / README)
SLOW = {"demo", "roll onboard", "design rgt", "replay"}   # never run to completion here (demo: minutes; the memo scenario: ~10 s; design rgt: a cycle's propagation)

E, O = "elsewhere", "diff"
RUNF = ["--format", "csv"]
SIM_WH = ["--set", "control.flux_source=\"warehouse\"", "--set", "control.start_epoch_utc=\"2023-03-01T00:00:00Z\""]
FLAG_CASES = {
    # demo (minutes a run): refused values reach its checks; the run itself is test_batch / test_demo_flight
    ("demo", "--warehouse"): (O, ["demo", "--warehouse", "{AFILE}"], ["demo", "--warehouse", "{GARBAGE}"]),
    ("demo", "--days"): (O, ["demo", "--days", "0"], ["demo", "--days", "-2"]),
    ("demo", "--mission"): (O, ["demo", "--mission", "{MISSING}"], ["demo", "--mission", "{GARBAGE}"]),
    ("demo", "--set"): (O, ["demo", "--set", "mission.nosuch=1"], ["demo", "--set", "mission.days=x"]),
    ("demo", "--ingest-only"): (E, "tests/test_mission_year.py::test_late_dates_of_a_long_demo_hold",
                                ["demo", "--ingest-only", "--days", "0"], ["demo", "--ingest-only", "--days", "-1"]),
    # replay (minutes a run: ingest and the batch over real days; the runs are tests/test_real_sentinel3a.py):
    # refused values reach its checks — a weak proof for --warehouse/--force/--quiet/--format, said in the README
    ("replay", "--mission"): (O, ["replay", "--mission", "{MISSING}"], ["replay", "--mission", "{GARBAGE}"]),
    ("replay", "--set"): (O, ["replay", "--mission", "{MISSING}", "--set", "rgt.nosuch=1"],
                          ["replay", "--mission", "{GARBAGE}", "--set", "rgt.step_s=x"]),
    ("replay", "--warehouse"): (O, ["replay", "--warehouse", "{NEW}r1", "--mission", "{MISSING}"],
                                ["replay", "--warehouse", "{NEW}r2", "--mission", "{GARBAGE}"]),
    ("replay", "--force"): (O, ["replay", "--force", "--mission", "{MISSING}"], ["replay", "--force", "--mission", "{GARBAGE}"]),
    ("replay", "--quiet"): (O, ["replay", "--quiet", "--mission", "{MISSING}"], ["replay", "--quiet", "--mission", "{GARBAGE}"]),
    ("replay", "--format"): (O, ["replay", "--format", "json", "--mission", "{MISSING}"], ["replay", "--format", "bogus"]),
    # design rgt (a 91-day propagation a run): refused values reach its checks; the runs are tests/test_rgt*.py
    ("design rgt", "--mission"): (O, ["design", "rgt", "--track", "1", "--mission", "{MISSING}"],
                                  ["design", "rgt", "--track", "1", "--mission", "{GARBAGE}"]),
    ("design rgt", "--set"): (O, ["design", "rgt", "--track", "1", "--set", "rgt.nosuch=1"],
                              ["design", "rgt", "--track", "1", "--set", "rgt.step_s=x"]),
    ("design rgt", "--track"): (O, ["design", "rgt", "--track", "0"], ["design", "rgt", "--track", "99999"]),
    ("design rgt", "--cycle"): (O, ["design", "rgt", "--track", "1", "--cycle", "0"], ["design", "rgt", "--track", "1", "--cycle", "-3"]),
    ("design rgt", "--step-s"): (O, ["design", "rgt", "--track", "1", "--step-s", "0.01"], ["design", "rgt", "--track", "1", "--step-s", "9999"]),
    ("design rgt", "--out"): (O, ["design", "rgt", "--out", "{AFILE}"], ["design", "rgt", "--out", "{ROOT}/nodir/rgt"]),
    ("design rgt", "--solve"): (E, "tests/test_rgt.py::test_solver_closes_a_short_exact_repeat_to_a_centimetre",
                                ["design", "rgt", "--solve", "--track", "0"], ["design", "rgt", "--solve", "--track", "-5"]),
    ("design rgt", "--format"): (E, "tests/test_rgt.py::test_design_rgt_cli_prints_and_writes",
                                 ["design", "rgt", "--track", "1", "--format", "bogus"], ["design", "rgt", "--track", "0", "--format", "json"]),
    ("ingest", "--warehouse"): (O, ["ingest", "--warehouse", "{NEW}a", "{OEM}"], ["ingest", "--warehouse", "{NEW}b", "{OEM}"]),
    ("ingest", "--satellite"): (O, ["ingest", "--warehouse", "{NEW}s", "{SP3M}"],
                                ["ingest", "--warehouse", "{NEW}s", "--satellite", "G01", "{SP3M}"]),
    ("ingest", "--profile"): (O, ["ingest", "--warehouse", "{NEW}p", "--profile", "rgtops_csv", "{CSV}"],
                              ["ingest", "--warehouse", "{NEW}p", "--profile", "nosuch", "{CSV}"]),
    ("ingest", "--format"): (O, ["ingest", "--warehouse", "{WH2}", "{OEM}"], ["ingest", "--warehouse", "{WH2}", "--format", "json", "{OEM}"]),
    ("export ephemeris", "--warehouse"): (O, BASE["export ephemeris"], ["export", "--warehouse", "{WH}", "ephemeris", "--satellite", "{SAT}", "--warehouse", "{TINY}"]),
    ("export ephemeris", "--satellite"): (O, BASE["export ephemeris"], ["export", "ephemeris", "--warehouse", "{WH}", "--satellite", "NOSUCH"]),
    ("export ephemeris", "--frame"): (O, BASE["export ephemeris"], BASE["export ephemeris"] + ["--frame", "J2000"]),
    ("export ephemeris", "--start"): (O, BASE["export ephemeris"], BASE["export ephemeris"] + ["--start", "2020-06-01T18:00:00Z"]),
    ("export ephemeris", "--end"): (O, BASE["export ephemeris"], BASE["export ephemeris"] + ["--end", "2020-06-01T18:00:00Z"]),
    ("export ephemeris", "--format"): (O, BASE["export ephemeris"], BASE["export ephemeris"] + ["--format", "oem"]),
    ("export ephemeris", "--output"): (O, BASE["export ephemeris"], BASE["export ephemeris"] + ["-o", "{OUT}/export.csv"]),
    ("sql", "--warehouse"): (O, BASE["sql"], ["sql", "--warehouse", "{TINY}", "SELECT count(*) AS n FROM ephemeris"]),
    ("sql", "--format"): (O, BASE["sql"] + ["--format", "csv"], BASE["sql"] + ["--format", "json"]),
    ("propagate", "--warehouse"): (O, ["propagate", "--initial", "{STATE}", "--duration-s", "60", "--step-s", "60",
                                       "--force-model", "{MODEL_NRL}", "--warehouse", "{WH2}"],
                                   ["propagate", "--initial", "{STATE}", "--duration-s", "60", "--step-s", "60",
                                    "--force-model", "{MODEL_NRL}", "--warehouse", "{TINY}x"]),
    ("propagate", "--initial"): (O, BASE["propagate"], ["propagate", "--initial", "{STATE2}", "--duration-s", "120", "--step-s", "60", "--force-model", "{MODEL}"]),
    ("propagate", "--duration-s"): (O, BASE["propagate"], ["propagate", "--initial", "{STATE}", "--duration-s", "60", "--step-s", "60", "--force-model", "{MODEL}"]),
    ("propagate", "--step-s"): (O, BASE["propagate"], ["propagate", "--initial", "{STATE}", "--duration-s", "120", "--step-s", "30", "--force-model", "{MODEL}"]),
    ("propagate", "--force-model"): (O, BASE["propagate"], ["propagate", "--initial", "{STATE}", "--duration-s", "120", "--step-s", "60"]),
    ("propagate", "--format"): (O, BASE["propagate"], BASE["propagate"] + ["--format", "json"]),
    ("propagate", "--output"): (O, BASE["propagate"], BASE["propagate"] + ["-o", "{OUT}/prop.csv"]),
    ("nodes", "--warehouse"): (O, ["nodes", "--warehouse", "{WH}", "--satellite", "{SAT}"], ["nodes", "--warehouse", "{TINY}", "--satellite", "{SAT}"]),
    ("nodes", "--satellite"): (O, ["nodes", "--warehouse", "{WH}", "--satellite", "{SAT}"], ["nodes", "--warehouse", "{WH}", "--satellite", "NOSUCH"]),
    ("nodes", "--ephemeris"): (O, BASE["nodes"], ["nodes", "--ephemeris", "{OEM}"]),
    ("nodes", "--start"): (O, BASE["nodes"], BASE["nodes"] + ["--start", "2020-06-01T18:00:00Z"]),
    ("nodes", "--end"): (O, BASE["nodes"], BASE["nodes"] + ["--end", "2020-06-01T18:00:00Z"]),
    ("nodes", "--interpolation"): (O, BASE["nodes"], BASE["nodes"] + ["--interpolation", "lagrange"]),
    ("nodes", "--format"): (O, BASE["nodes"], BASE["nodes"] + ["--format", "json"]),
    ("roll profile", "--ephemeris"): (O, BASE["roll profile"], ["roll", "profile", "--ephemeris", "{DAY}", "--reference", "{REF}", "--step-s", "60"]),
    ("roll profile", "--satellite"): (O, BASE["roll profile"], BASE["roll profile"] + ["--satellite", "NOSUCH"]),
    ("roll profile", "--reference"): (O, BASE["roll profile"], ["roll", "profile", "--ephemeris", "{OEM}", "--reference", "{REF2}", "--step-s", "60"]),
    ("roll profile", "--step-s"): (O, BASE["roll profile"], ["roll", "profile", "--ephemeris", "{OEM}", "--reference", "{REF}", "--step-s", "120"]),
    ("roll profile", "--topography"): (O, BASE["roll profile"], BASE["roll profile"] + ["--topography", "{MISSING}"]),
    ("roll profile", "--mission"): (O, BASE["roll profile"], ["roll", "profile", "--ephemeris", "{OEM}", "--reference", "{REF2}", "--step-s", "60", "--mission", "{MISSION_P}"]),
    ("roll profile", "--set"): (O, ["roll", "profile", "--ephemeris", "{OEM}", "--reference", "{REF2}", "--step-s", "60"],
                                ["roll", "profile", "--ephemeris", "{OEM}", "--reference", "{REF2}", "--step-s", "60",
                                 "--set", "pointing.roll_limit_deg=0.001"]),
    ("roll profile", "--format"): (O, BASE["roll profile"], BASE["roll profile"] + ["--format", "json"]),
    ("roll fit", "--profile"): (O, BASE["roll fit"], ["roll", "fit", "--profile", "{PROF2}"]),
    ("roll fit", "--segment-s"): (O, BASE["roll fit"], BASE["roll fit"] + ["--segment-s", "1200"]),
    ("roll fit", "--order"): (O, BASE["roll fit"], BASE["roll fit"] + ["--order", "3"]),
    ("roll fit", "--adaptive"): (O, BASE["roll fit"], BASE["roll fit"] + ["--adaptive"]),
    ("roll fit", "--tolerance-arcsec"): (O, BASE["roll fit"] + ["--load", "{OUT}/t.load"],
                                         BASE["roll fit"] + ["--load", "{OUT}/t.load", "--tolerance-arcsec", "1e-9"]),
    ("roll fit", "--basis"): (O, BASE["roll fit"], BASE["roll fit"] + ["--basis", "POWER_TAU"]),
    ("roll fit", "--method"): (O, BASE["roll fit"], BASE["roll fit"] + ["--method", "lsq"]),
    ("roll fit", "--load"): (O, BASE["roll fit"], BASE["roll fit"] + ["--load", "{OUT}/roll.load"]),
    ("roll fit", "--spacecraft"): (O, BASE["roll fit"] + ["--load", "{OUT}/a.load"],
                                   BASE["roll fit"] + ["--load", "{OUT}/a.load", "--spacecraft", "XYZ"]),
    ("roll fit", "--mission"): (O, BASE["roll fit"], BASE["roll fit"] + ["--mission", "{MISSION_P}"]),
    ("roll fit", "--set"): (O, BASE["roll fit"], BASE["roll fit"] + ["--set", "pointing.order=3"]),
    ("roll fit", "--format"): (O, BASE["roll fit"], BASE["roll fit"] + ["--format", "csv"]),
    # roll onboard: a run costs 10-30 s (the memo scenario, or two files at 1 s), so its flags are shown
    # reaching the command's checks; tests/test_cli_roll.py runs both forms and checks the numbers
    ("roll onboard", "--ephemeris"): (O, ["roll", "onboard", "--ephemeris", "{OEM}"],
                                      ["roll", "onboard", "--ephemeris", "{MISSING}", "--reference-ephemeris", "{OEM}"]),
    ("roll onboard", "--reference-ephemeris"): (O, ["roll", "onboard", "--reference-ephemeris", "{OEM}"],
                                                ["roll", "onboard", "--ephemeris", "{OEM}", "--reference-ephemeris", "{MISSING}"]),
    ("roll onboard", "--satellite"): (O, ["roll", "onboard", "--satellite", "NOSUCH"],
                                      ["roll", "onboard", "--ephemeris", "{OEM}", "--reference-ephemeris", "{OEM}", "--satellite", "NOSUCH"]),
    ("roll onboard", "--spacing-s"): (O, ["roll", "onboard", "--spacing-s", "0.5"], ["roll", "onboard", "--spacing-s", "x"]),
    ("roll onboard", "--hours"): (O, ["roll", "onboard", "--hours", "99"], ["roll", "onboard", "--hours", "0.1"]),
    ("roll onboard", "--offset-west-m"): (O, ["roll", "onboard", "--ephemeris", "{OEM}", "--reference-ephemeris", "{MISSING}"],
                                          ["roll", "onboard", "--ephemeris", "{OEM}", "--reference-ephemeris", "{MISSING}", "--offset-west-m", "5"]),
    ("roll onboard", "--dinc-deg"): (O, ["roll", "onboard", "--ephemeris", "{OEM}", "--reference-ephemeris", "{MISSING}"],
                                     ["roll", "onboard", "--ephemeris", "{OEM}", "--reference-ephemeris", "{MISSING}", "--dinc-deg", "1"]),
    ("roll onboard", "--format"): (E, "tests/test_cli_roll.py::test_onboard_table",
                                   ["roll", "onboard", "--hours", "99"], ["roll", "onboard", "--hours", "99", "--format", "bogus"]),
    ("attitude", "--ephemeris"): (O, BASE["attitude"], ["attitude", "--ephemeris", "{DAY}", "--step-s", "300"]),
    ("attitude", "--satellite"): (O, BASE["attitude"], BASE["attitude"] + ["--satellite", "NOSUCH"]),
    ("attitude", "--roll"): (O, BASE["attitude"], BASE["attitude"] + ["--roll", "{PROF}"]),
    ("attitude", "--step-s"): (O, BASE["attitude"], ["attitude", "--ephemeris", "{OEM}", "--step-s", "600"]),
    ("attitude", "--targets"): (O, BASE["attitude"], BASE["attitude"] + ["--targets", "{TARGETS}"]),
    ("attitude", "--mission"): (O, BASE["attitude"], BASE["attitude"] + ["--mission", "{MISSION_P}"]),
    ("attitude", "--set"): (O, ["attitude", "--ephemeris", "{OEM}", "--set", "attitude.step_s=300.0"],
                            ["attitude", "--ephemeris", "{OEM}", "--set", "attitude.step_s=600.0"]),
    ("attitude", "--format"): (O, BASE["attitude"], BASE["attitude"] + ["--format", "json"]),
    ("plan burns", "--delta-sma-m"): (O, BASE["plan burns"], ["plan", "burns", "--mission", "{ACQ}", "--delta-sma-m", "1000"]),
    ("plan burns", "--sma-m"): (O, BASE["plan burns"], BASE["plan burns"] + ["--sma-m", "7000000"]),
    ("plan burns", "--mission"): (O, BASE["plan burns"], ["plan", "burns", "--delta-sma-m", "1544"]),
    ("plan burns", "--set"): (O, BASE["plan burns"], BASE["plan burns"] + ["--set", "spacecraft.isp_s=300.0"]),
    ("plan burns", "--format"): (O, BASE["plan burns"], BASE["plan burns"] + ["--format", "csv"]),
    ("plan maintenance", "--decay-m-per-day"): (O, BASE["plan maintenance"], BASE["plan maintenance"] + ["--decay-m-per-day", "-5"]),
    ("plan maintenance", "--mission"): (O, BASE["plan maintenance"], ["plan", "maintenance"]),
    ("plan maintenance", "--set"): (O, BASE["plan maintenance"], BASE["plan maintenance"] + ["--set", "maneuver.band_km=2.0"]),
    ("plan maintenance", "--format"): (O, BASE["plan maintenance"], BASE["plan maintenance"] + ["--format", "csv"]),
    ("plan acquisition", "--decay-m-per-day"): (O, BASE["plan acquisition"], BASE["plan acquisition"] + ["--decay-m-per-day", "-50"]),
    ("plan acquisition", "--mission"): (O, BASE["plan acquisition"], ["plan", "acquisition", "--mission", "{MAINT}"]),
    ("plan acquisition", "--set"): (O, BASE["plan acquisition"], BASE["plan acquisition"] + ["--set", "maneuver.acquisition_burns=3"]),
    ("plan acquisition", "--format"): (O, BASE["plan acquisition"], BASE["plan acquisition"] + ["--format", "csv"]),
    ("design repeat", "--swath-km"): (O, BASE["design repeat"], BASE["design repeat"] + ["--swath-km", "8"]),
    ("design repeat", "--overlap-km"): (O, BASE["design repeat"], BASE["design repeat"] + ["--overlap-km", "1"]),
    ("design repeat", "--alt-km"): (O, BASE["design repeat"], BASE["design repeat"] + ["--alt-km", "300:500"]),
    ("design repeat", "--revs"): (O, BASE["design repeat"], BASE["design repeat"] + ["--revs", "40:90"]),
    ("design repeat", "--direction"): (O, BASE["design repeat"], BASE["design repeat"] + ["--direction", "eastward"]),
    ("design repeat", "--sort"): (O, BASE["design repeat"], BASE["design repeat"] + ["--sort", "mean_sma_m"]),
    ("design repeat", "--descending"): (O, BASE["design repeat"], BASE["design repeat"] + ["--descending"]),
    ("design repeat", "--no-coverage"): (O, ["design", "repeat", "--swath-km", "6", "--overlap-km", "0.4", "--alt-km", "380:400", "--revs", "70:80"],
                                         ["design", "repeat", "--swath-km", "6", "--overlap-km", "0.4", "--alt-km", "380:400", "--revs", "70:80", "--no-coverage"]),
    ("design repeat", "--format"): (O, BASE["design repeat"], BASE["design repeat"] + ["--format", "csv"]),
    ("coverage", "--warehouse"): (O, WAREHOUSE_READERS[5], ["coverage", "--warehouse", "{TINY}", "--satellite", "{SAT}"]),
    ("coverage", "--satellite"): (O, WAREHOUSE_READERS[5], ["coverage", "--warehouse", "{WH}", "--satellite", "NOSUCH"]),
    ("coverage", "--ephemeris"): (O, BASE["coverage"], ["coverage", "--ephemeris", "{OEM}"]),
    ("coverage", "--object"): (O, ["coverage", "--ephemeris", "{TWO}", "--object", "UNKNOWN"], ["coverage", "--ephemeris", "{TWO}", "--object", "OTHER"]),
    ("coverage", "--n-crossings"): (O, BASE["coverage"], BASE["coverage"] + ["--n-crossings", "3"]),
    ("coverage", "--first"): (O, BASE["coverage"] + ["--n-crossings", "3"], BASE["coverage"] + ["--n-crossings", "3", "--first"]),
    ("coverage", "--crossings"): (O, BASE["coverage"], BASE["coverage"] + ["--crossings"]),
    ("coverage", "--lat-bands-deg"): (O, BASE["coverage"], BASE["coverage"] + ["--lat-bands-deg", "0,30,60"]),
    ("coverage", "--mission"): (O, BASE["coverage"], BASE["coverage"] + ["--mission", "{MISSION_P}"]),
    ("coverage", "--set"): (O, BASE["coverage"], BASE["coverage"] + ["--set", "coverage.swath_km=500.0"]),
    ("coverage", "--format"): (O, BASE["coverage"], BASE["coverage"] + ["--format", "csv"]),
    # simulate control: 20 orbits at constant flux (~1 s); its numbers are tests/test_cli_design_simulate.py's
    ("simulate control", "--warehouse"): (O, BASE["simulate control"] + SIM_WH + ["--warehouse", "{TINY}x"],
                                          BASE["simulate control"] + SIM_WH + ["--warehouse", "{WH}"]),
    ("simulate control", "--mission"): (O, BASE["simulate control"], ["simulate", "control", "--set", "control.n_orbits=20",
                                                                      "--set", "control.flux_source=\"constant\""]),
    ("simulate control", "--set"): (O, BASE["simulate control"], BASE["simulate control"] + ["--set", "control.noise_sigma_m=0.0"]),
    ("simulate control", "--monte-carlo"): (O, BASE["simulate control"], BASE["simulate control"] + ["--monte-carlo", "2"]),
    ("simulate control", "--workers"): (O, BASE["simulate control"] + ["--monte-carlo", "2", "--workers", "1"],
                                        BASE["simulate control"] + ["--monte-carlo", "2", "--workers", "0"]),
    ("simulate control", "--maneuvers"): (O, BASE["simulate control"], BASE["simulate control"] + ["--maneuvers"]),
    ("simulate control", "--format"): (O, BASE["simulate control"], BASE["simulate control"] + ["--format", "csv"]),
    ("run", "--warehouse"): (O, ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--quiet"] + RUNF,
                             ["run", "--warehouse", "{TINY}x", "--date", "2020-06-01", "--quiet"] + RUNF),
    ("run", "--date"): (O, ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--quiet"] + RUNF,
                        ["run", "--warehouse", "{TINYC}", "--date", "2020-06-02", "--quiet"] + RUNF),
    ("run", "--through"): (O, ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--quiet"] + RUNF,
                           ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--through", "2020-06-02", "--quiet"] + RUNF),
    ("run", "--force"): (O, ["run", "--warehouse", "{TINYF}", "--date", "2020-06-01", "--quiet", "--stage", "nodes"] + RUNF,
                         ["run", "--warehouse", "{TINYF}", "--date", "2020-06-01", "--quiet", "--stage", "nodes", "--force"] + RUNF,
                         ["run", "--warehouse", "{TINYF}", "--date", "2020-06-01", "--quiet", "--stage", "nodes"]),
    ("run", "--stage"): (O, ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--quiet"] + RUNF,
                         ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--quiet", "--stage", "nodes"] + RUNF),
    ("run", "--quiet"): (O, ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--stage", "nodes"] + RUNF,
                         ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--stage", "nodes", "--quiet"] + RUNF),
    ("run", "--jobs"): (O, ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--quiet", "--stage", "nodes", "--jobs", "1"] + RUNF,
                        ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--quiet", "--stage", "nodes", "--jobs", "2"] + RUNF),
    ("run", "--stage-jobs"): (O, ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--quiet", "--stage", "nodes", "--stage-jobs", "1"] + RUNF,
                              ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--quiet", "--stage", "nodes", "--stage-jobs", "0"] + RUNF),
    ("run", "--create"): (O, ["run", "--warehouse", "{NEW}r", "--date", "2020-06-01", "--quiet", "--stage", "nodes"] + RUNF,
                          ["run", "--warehouse", "{NEW}r", "--date", "2020-06-01", "--quiet", "--stage", "nodes", "--create"] + RUNF),
    ("run", "--mission"): (O, ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--quiet", "--stage", "nodes"] + RUNF,
                           ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--quiet", "--stage", "nodes", "--mission", "{MISSION_S}"] + RUNF),
    ("run", "--set"): (O, ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--quiet", "--stage", "nodes"] + RUNF,
                       ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--quiet", "--stage", "nodes", "--set", "mission.satellite=\"L98\""] + RUNF),
    ("run", "--format"): (O, ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--quiet", "--stage", "nodes"] + RUNF,
                          ["run", "--warehouse", "{TINYC}", "--date", "2020-06-01", "--quiet", "--stage", "nodes", "--format", "json"]),
    ("verify", "--warehouse"): (O, BASE["verify"], ["verify", "--warehouse", "{TINY}x", "{REL}"]),
    # campaign: one 20-orbit constant-flux member (~1 s), a fresh warehouse per invocation ({NEWC})
    ("campaign", "--warehouse"): (O, BASE["campaign"], ["campaign", "--spec", "{SPEC}", "--warehouse", "{AFILE}", "--workers", "0"]),
    ("campaign", "--spec"): (O, BASE["campaign"], ["campaign", "--spec", "{SPEC2}", "--warehouse", "{NEWC}", "--workers", "0"]),
    ("campaign", "--scheduler"): (O, BASE["campaign"], BASE["campaign"] + ["--scheduler", "tcp://127.0.0.1:1"]),
    ("campaign", "--workers"): (O, BASE["campaign"], BASE["campaign"][:-2] + ["--workers", "-1"]),
    ("campaign", "--no-page"): (O, BASE["campaign"], BASE["campaign"] + ["--no-page"]),
    ("campaign", "--quiet"): (O, BASE["campaign"], BASE["campaign"] + ["--quiet"]),
    ("campaign", "--format"): (O, BASE["campaign"], BASE["campaign"] + ["--format", "csv"]),
}


# ---- walking the parser ------------------------------------------------------------------------------

def leaves():
    """{"export ephemeris": parser, ...}: every sub-command without further sub-commands."""
    out = {}

    def walk(p, path):
        subs = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs:
            out[" ".join(path)] = p
        for a in subs:
            for name, sp in a.choices.items():
                walk(sp, path + (name,))

    walk(build_parser(), ())
    return out


LEAVES = leaves()


def shown_flags(p) -> dict[str, argparse.Action]:
    """Long option name → action, for the options ``--help`` shows (not -h)."""
    return {max(a.option_strings, key=len): a for a in p._actions
            if a.option_strings and a.help != argparse.SUPPRESS and not isinstance(a, argparse._HelpAction)}


def all_flags(p) -> dict[str, argparse.Action]:
    return {max(a.option_strings, key=len): a for a in p._actions
            if a.option_strings and not isinstance(a, argparse._HelpAction)}


# ---- running ------------------------------------------------------------------------------------------

class Env:
    def __init__(self, root: Path, paths: dict[str, str]):
        self.root, self.paths, self._memo, self._n = root, paths, {}, 0

    def fill(self, argv):
        out = []
        for a in argv:
            if "{TINYC}" in a:   # a fresh empty warehouse per invocation
                self._n += 1
                a = a.replace("{TINYC}", str(_tiny(self.root / f"tinyc{self._n}")))
            if "{NEWC}" in a:    # a fresh (not yet existing) folder per invocation
                self._n += 1
                a = a.replace("{NEWC}", str(self.root / f"newc{self._n}"))
            for k, v in self.paths.items():
                a = a.replace("{" + k + "}", v)
            out.append(a)
        return out

    def snapshot(self):
        snap = {}
        for p in sorted(self.root.rglob("*")):
            st = p.lstat()
            snap[str(p.relative_to(self.root))] = (p.is_dir(), st.st_size, st.st_mtime_ns)
        return snap

    def run(self, argv, memo=True):
        key = tuple(argv)
        if memo and key in self._memo:
            return self._memo[key]
        filled = self.fill(argv)
        before = self.snapshot()
        out, err = io.StringIO(), io.StringIO()
        tb = None
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                rc = main(filled)
            except SystemExit as exc:
                rc = exc.code
            except BaseException:  # noqa: BLE001 - a traceback is what this test exists to catch
                rc, tb = "traceback", traceback.format_exc()
        after = self.snapshot()
        changed = {k: v for k, v in after.items() if before.get(k) != v}
        created = {}
        for k, (is_dir, *_rest) in sorted(changed.items()):
            if not is_dir:
                created[_norm_path(k)] = hashlib.sha256((self.root / k).read_bytes()).hexdigest()[:16]
        res = Result(filled, rc, out.getvalue(), err.getvalue(), tb, changed, created)
        if memo:
            self._memo[key] = res
        return res


def _norm_path(rel: str) -> str:
    return re.sub(r"^(tinyc|newc)\d+", r"\1", rel)


class Result:
    def __init__(self, argv, rc, out, err, tb, changed, created):
        self.argv, self.rc, self.out, self.err, self.tb, self.changed, self.created = \
            argv, rc, out, err, tb, changed, created

    def outcome(self, root: Path):
        """What a user observes; wall-clock noise (durations, the fresh warehouse's name) masked."""
        def clean(s):
            s = s.replace(str(root), "<root>")
            s = re.sub(r"(tinyc|newc)\d+", r"\1", s)
            s = re.sub(r"\d+\.\d+ s\b", "<s>", s)
            s = re.sub(r"(,|\"duration_s\": )\d+\.\d+", r"\1<dur>", s)
            return s
        # stamps of wall-clock time (run records, the report of a run, the ingest log, campaign timings)
        noisy = r"^tinyc[^/]*/(runs|reports)/|^tinyf/(runs|reports)/|(^|/)ingest_log/|campaign_timings/|catalog|\.lock"
        created = {k: v for k, v in self.created.items() if not re.search(noisy, k)}
        return (self.rc, clean(self.out), clean(self.err), tuple(sorted(created.items())))

    def __repr__(self):
        return (f"argv={self.argv}\nrc={self.rc}\nstdout={self.out[:1500]}\nstderr={self.err[:3000]}\n"
                f"traceback={self.tb}\nchanged={list(self.changed)[:20]}")


def _tiny(path: Path) -> Path:
    from pipeline.warehouse import Warehouse

    Warehouse(path).refresh_catalog()
    return path


@pytest.fixture(scope="module")
def env(tmp_path_factory):
    require_path(DATA)
    from ops import timescales as ts
    from ops.geodesy import ecef_to_geodetic
    from pipeline.ingest.base import IngestOptions
    from pipeline.ingest.reftrack_csv import write_csv
    from pipeline.ingest.service import ingest_files, read_ephemeris_file
    from pipeline.warehouse import Warehouse

    root = tmp_path_factory.mktemp("walk")
    inp = root / "inputs"
    inp.mkdir()
    p = {}
    for name, src in (("OEM", "ephemeris/oem/LEO_10s.oem"), ("SP3M", "ephemeris/sp3/example-d-1.sp3"),
                      ("SW", "flux/SW-Last5Years.txt")):
        shutil.copy(DATA / src, inp / Path(src).name)
        p[name] = str(inp / Path(src).name)
    for name, ex in (("ACQ", "lee1997_acquisition.toml"), ("MAINT", "lee1997_maintenance.toml"), ("RUN8", "tmla_run8.toml")):
        p[name] = str(ROOT / "examples" / ex)
    oem = read_ephemeris_file(p["OEM"])
    r0, v0 = oem.r_gcrf_m[0], oem.v_gcrf_mps[0]
    epoch = ts.format_iso_utc(ts.tt_s_to_utc(oem.t_tt_s[:1]), 6)[0]
    state = {"epoch_utc": epoch, "frame": "GCRF", "r_m": [float(x) for x in r0], "v_mps": [float(x) for x in v0]}
    (inp / "state.json").write_text(json.dumps(state))
    (inp / "state2.json").write_text(json.dumps(dict(state, r_m=[float(x) * 1.001 for x in r0])))
    (inp / "model.json").write_text(json.dumps({"gravity": {"model": "j2"}, "drag": {"model": "none"}, "third_body": []}))
    (inp / "model_nrl.json").write_text(json.dumps({"gravity": {"model": "two_body"},
                                                    "drag": {"model": "nrlmsise00", "space_weather": "warehouse"}}))
    p.update(STATE=str(inp / "state.json"), STATE2=str(inp / "state2.json"), MODEL=str(inp / "model.json"),
             MODEL_NRL=str(inp / "model_nrl.json"))
    cwd = root / "cwd"
    cwd.mkdir()
    old = os.getcwd()
    os.chdir(cwd)   # the default ./warehouse lands here, never in the repository
    e = Env(root, p)
    # a day of J2 states from the OEM's first state: nodes, coverage and a stored warehouse
    res = e.run(["propagate", "--initial", "{STATE}", "--duration-s", "86400", "--step-s", "60", "--force-model",
                 "{MODEL}", "--format", "oem", "-o", str(inp / "day.oem")], memo=False)
    assert res.rc == 0, res
    p["DAY"] = str(inp / "day.oem")
    # two objects in one OEM: the day as UNKNOWN, its second half again as OTHER
    text = (inp / "day.oem").read_text()
    head, meta = text[:text.index("META_START")], text[text.index("META_START"):]
    lines = meta.splitlines()
    data = [i for i, ln in enumerate(lines) if ln[:4].isdigit()]
    second = lines[:data[0]] + lines[data[len(data) // 2]:]
    second = [ln.replace("OBJECT_ID = UNKNOWN", "OBJECT_ID = OTHER").replace(
        "START_TIME = 2020-06-01T12:00:00", "START_TIME = " + lines[data[len(data) // 2]][:19]) for ln in second]
    (inp / "two.oem").write_text(head + meta.rstrip("\n") + "\n\n" + "\n".join(second) + "\n")
    p["TWO"] = str(inp / "two.oem")
    # the reference track under the OEM (its sub-satellite points), and one 0.01 deg north of it
    lat, lon, _ = ecef_to_geodetic(oem.r_itrf_m)
    labels = ts.tt_s_to_utc(oem.t_tt_s)
    for name, dlat in (("REF", 0.0), ("REF2", 0.01)):
        f = inp / f"{name.lower()}.csv"
        f.write_bytes(write_csv(np.ones(lat.size, int), np.degrees(lat) + dlat, np.degrees(lon), epoch_utc=labels))
        p[name] = str(f)
    for name, step in (("PROF", "10"), ("PROF2", "30")):
        res = e.run(["roll", "profile", "--ephemeris", "{OEM}", "--reference", "{REF2}", "--step-s", step,
                     "--format", "csv"], memo=False)
        assert res.rc == 0, res
        (inp / f"{name.lower()}.csv").write_text(res.out)
        p[name] = str(inp / f"{name.lower()}.csv")
    mid = len(lat) // 2
    (inp / "targets.csv").write_text("name,lat_deg,lon_deg,h_m,earliest_utc,latest_utc\n"
                                     f"T1,{np.degrees(lat[mid]) + 0.05},{np.degrees(lon[mid])},0.0,"
                                     "2020-06-01T12:00:00Z,2020-06-01T13:00:00Z\n")
    p["TARGETS"] = str(inp / "targets.csv")
    (inp / "mission_p.toml").write_text("[pointing]\norder = 3\nroll_limit_deg = 0.0001\n[coverage]\nswath_km = 400.0\n"
                                        "[attitude]\naem_version = \"1.0\"\nyaw_threshold_deg = 0.0\n")
    (inp / "mission_s.toml").write_text("[mission]\nsatellite = \"L97\"\n")
    p.update(MISSION_P=str(inp / "mission_p.toml"), MISSION_S=str(inp / "mission_s.toml"))
    (inp / "garbage.bin").write_bytes(bytes(range(256)) * 8 + b"\x00\xff garbage")
    (inp / "afile").write_text("a file, not a folder\n")
    p.update(GARBAGE=str(inp / "garbage.bin"), MISSING=str(root / "nosuch" / "missing.txt"), AFILE=str(inp / "afile"))
    (inp / "spec.toml").write_text(f'[campaign]\nid = "walk"\nmission = "{p["RUN8"]}"\nn_seeds = 1\n'
                                   'set = ["control.n_orbits=20", "control.flux_source=\\"constant\\""]\n')
    (inp / "spec2.toml").write_text(f'[campaign]\nid = "walk2"\nmission = "{p["RUN8"]}"\nn_seeds = 2\n'
                                    'set = ["control.n_orbits=20", "control.flux_source=\\"constant\\""]\n')
    p.update(SPEC=str(inp / "spec.toml"), SPEC2=str(inp / "spec2.toml"), TINYF=str(_tiny(root / "tinyf")))
    # warehouses: WH holds the day, WH2 the OEM (re-ingested by a case), TINY an empty one, EMPTY a bare folder
    wh = Warehouse(root / "wh")
    outs = ingest_files(wh, [p["DAY"], p["SW"]], IngestOptions())
    assert [o.status for o in outs] == ["accepted", "accepted"], outs
    p["SAT"] = outs[0].object_ids[0]
    wh2 = Warehouse(root / "wh2")
    oem_id = ingest_files(wh2, [p["OEM"]], IngestOptions())[0].object_ids[0]
    p.update(WH=str(root / "wh"), WH2=str(root / "wh2"), TINY=str(_tiny(root / "tiny")), NEW=str(root / "new"),
             OUT=str(root / "out"))
    (root / "empty").mkdir()
    (root / "out").mkdir()
    p["EMPTY"] = str(root / "empty")
    res = e.run(["export", "ephemeris", "--warehouse", "{WH2}", "--satellite", oem_id, "-o", str(inp / "eph.csv")],
                memo=False)
    assert res.rc == 0, res
    p["CSV"] = str(inp / "eph.csv")
    rel = root / "relhome" / "release" / "2020-06-01"
    rel.mkdir(parents=True)
    (rel / "manifest.json").write_text(json.dumps({"date": "2020-06-01", "satellite": p["SAT"], "files": []}))
    p["REL"] = str(rel)
    yield e
    os.chdir(old)


# ---- the tests -----------------------------------------------------------------------------------------

def test_every_command_and_flag_has_a_case():
    """A command or a flag shown by --help without a case here fails: add its case when you add it."""
    assert set(LEAVES) == set(BASE), f"leaves without a BASE case: {set(LEAVES) - set(BASE)}; stale: {set(BASE) - set(LEAVES)}"
    want = {(leaf, f) for leaf, p in LEAVES.items() for f in shown_flags(p)}
    assert want - set(FLAG_CASES) == set(), f"flags without a case in FLAG_CASES: {sorted(want - set(FLAG_CASES))}"
    assert set(FLAG_CASES) - want == set(), f"cases for flags --help does not show: {sorted(set(FLAG_CASES) - want)}"
    for (leaf, flag), case in FLAG_CASES.items():
        if case[0] == E:   # the test named for the full effect exists
            file, _, name = case[1].partition("::")
            text = (ROOT / file).read_text()
            assert not name or f"def {name}(" in text, f"{leaf} {flag}: {case[1]} not found"
            assert flag in text or flag.lstrip("-").replace("-", "_") in text, f"{case[1]} does not use {flag}"


def test_help_is_true():
    """Every --help lists real defaults (a default that is not one of the choices is a lie, issue 20 item 8)
    and names no file the user does not have."""
    for leaf, p in LEAVES.items():
        for flag, a in all_flags(p).items():
            if a.choices and a.default not in (None, argparse.SUPPRESS):
                assert a.default in a.choices, f"{leaf} {flag}: default {a.default!r} not in {a.choices}"
            if flag == "--format" and a.help:
                m = re.search(r"default (\w+)", a.help)
                assert m and m.group(1) in a.choices, f"{leaf} --format help: {a.help!r}"
        text = p.format_help()
        assert "DESIGN.md" not in text, f"rgtops {leaf} --help names DESIGN.md"


def _bad_inputs(leaf: str, p) -> list[tuple[str, list[str], list[str]]]:
    """(what, argv, strings one of which the error line must contain) derived from the leaf's actions."""
    base = BASE[leaf]
    cases = []

    def with_opt(flag, value):
        argv = list(base)
        if flag in argv:
            i = argv.index(flag)
            argv[i + 1] = value
            return argv
        return argv + [flag, value]

    for flag, a in all_flags(p).items():
        if flag == "--warehouse" or a.nargs == 0:
            continue
        meta = str(a.metavar or "").upper()
        if a.type not in (None, str):
            cases.append((f"{flag} not a number", with_opt(flag, "abc"), [flag, "abc"]))
        if a.choices:
            cases.append((f"{flag} not a choice", with_opt(flag, "bogus"), [flag]))
        if a.dest in ("output", "load"):
            target = "{ROOT}/nodir/out.x"
            cases.append((f"{flag} in a missing folder", with_opt(flag, target), [flag, "nodir"]))
        elif re.search(r"FILE|\.JSON|GRID", meta):
            cases.append((f"{flag} missing file", with_opt(flag, "{MISSING}"), ["missing.txt", flag]))
            cases.append((f"{flag} garbage file", with_opt(flag, "{GARBAGE}"), ["garbage.bin", flag]))
        if a.dest == "sets":
            cases.append(("--set unknown key", base + ["--set", "pointing.nosuch=3"], ["pointing.nosuch"]))
            cases.append(("--set wrong type", base + ["--set", "pointing.order=abc"], ["pointing.order"]))
            cases.append(("--set no section", base + ["--set", "pointingorder=3"], ["pointingorder"]))
        if a.dest in ("date", "through", "start", "end"):
            cases.append((f"{flag} bad date", with_opt(flag, "2025-13-01"), [flag]))
        if a.dest == "satellite" and leaf not in ("ingest",):
            argv = with_opt(flag, "NOSUCH")
            if leaf == "roll onboard":
                argv = ["roll", "onboard", "--ephemeris", "{OEM}", "--reference-ephemeris", "{OEM}", flag, "NOSUCH"]
            cases.append((f"{flag} unknown", argv, ["NOSUCH"]))
    for a in p._actions:   # positional files (ingest FILE..., verify DIR/release/DATE)
        if not a.option_strings and a.dest in ("files", "release_dir"):
            argv = [x for x in base if x != ("{OEM}" if a.dest == "files" else "{REL}")]
            cases.append((f"{a.dest} missing", argv + ["{MISSING}"], ["missing.txt"]))
            cases.append((f"{a.dest} garbage", argv + ["{GARBAGE}"], ["garbage.bin"]))
    return cases


BAD = [(leaf, what, argv, needles) for leaf, p in LEAVES.items() for what, argv, needles in _bad_inputs(leaf, p)]


def _check_refused(env, res, needles, allow_changes=()):
    assert res.tb is None, f"traceback:\n{res}"
    assert res.rc not in (0, None), f"exit status 0 for a bad input:\n{res}"
    lines = [ln for ln in res.err.splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith("rgtops: error:")]
    assert len(errors) == 1, f"expected exactly one 'rgtops: error:' line:\n{res}"
    assert "Traceback" not in res.err and "Traceback" not in res.out, res
    assert any(n.replace("{ROOT}/", "") in errors[0] for n in needles), f"the error names none of {needles}:\n{res}"
    changed = [k for k in res.changed if not any(k.startswith(a) for a in allow_changes)]
    assert not changed, f"a refused command changed files: {changed}\n{res}"


@pytest.mark.parametrize("leaf,what,argv,needles", BAD, ids=[f"{b[0]}: {b[1]}" for b in BAD])
def test_bad_input_is_one_line_and_changes_nothing(env, leaf, what, argv, needles):
    argv = [a.replace("{ROOT}", str(env.root)) for a in argv]
    res = env.run(argv, memo=False)
    allow = ("new",) if leaf == "ingest" else ()   # ingest records a rejected file (README: ingest_log, quarantine)
    _check_refused(env, res, needles, allow)
    if leaf == "ingest" and res.changed:
        tables = {Path(k).parts[1] for k in res.changed if len(Path(k).parts) > 1}
        # the catalog and its recipe digest (Warehouse.refresh_catalog) beside the records of the file
        assert tables <= {"ingest_log", "quarantine", "catalog.duckdb", ".catalog.recipe", ".write.lock"}, res.changed


@pytest.mark.parametrize("argv", WAREHOUSE_READERS, ids=[" ".join(a[:2]) for a in WAREHOUSE_READERS])
@pytest.mark.parametrize("where", ["typo", "empty"])
def test_reading_commands_refuse_a_folder_that_is_not_a_warehouse(env, argv, where):
    """Issue 20 item 5: a typo'd --warehouse is not created, an empty folder is not read as 'no data'."""
    bad = "{ROOT}/typo_wh" if where == "typo" else "{EMPTY}"
    argv = [a for a in argv]
    i = argv.index("--warehouse")
    argv[i + 1] = bad.replace("{ROOT}", str(env.root))
    res = env.run(argv, memo=False)
    _check_refused(env, res, ["--warehouse"])
    assert not (env.root / "typo_wh").exists()


CASES = sorted(FLAG_CASES.items())


@pytest.mark.parametrize("key,case", CASES, ids=[f"{k[0]} {k[1]}" for k, _ in CASES])
def test_every_flag_changes_what_the_command_does(env, key, case):
    a, b = case[1 if case[0] == O else 2], case[2 if case[0] == O else 3]
    if case[0] == O and len(case) > 3:   # a setup invocation first (the run --force case: a warehouse already run)
        env.run(case[3], memo=False)
    memo = not (case[0] == O and len(case) > 3)
    ra, rb = env.run(a, memo=memo), env.run(b, memo=memo)
    for r in (ra, rb):
        assert r.tb is None, f"traceback:\n{r}"
        lines = [ln for ln in r.err.splitlines() if ln.startswith("rgtops: error:")]
        assert len(lines) <= 1, r
    assert ra.outcome(env.root) != rb.outcome(env.root), \
        f"{key[0]} {key[1]}: the flag made no observable difference\n--- a:\n{ra}\n--- b:\n{rb}"
    if key[0] not in SLOW and case[0] == O:   # at least one of the two did its job (exit 3 = a batch with no input)
        assert any("rgtops: error:" not in r.err for r in (ra, rb)), \
            f"{key}: both invocations refused — the case proves nothing about the flag's effect\n{ra}\n{rb}"


# ---- the numbered items of issue 20, each as its command showed it -------------------------------------

def _ok(res):
    assert res.tb is None and res.rc == 0, res
    return res


def test_item1_roll_fit_honours_set(env):
    """`--set pointing.order=3` was read as args.set (None): the fit stayed 7th order."""
    segs = json.loads(_ok(env.run(["roll", "fit", "--profile", "{PROF}", "--set", "pointing.order=3", "--format", "json"])).out)
    assert {s["order"] for s in segs} == {3}
    segs = json.loads(_ok(env.run(["roll", "fit", "--profile", "{PROF}", "--format", "json"])).out)
    assert {s["order"] for s in segs} == {7}


def _strict_json(text):
    def bad(c):
        raise ValueError(f"non-JSON constant {c}")
    return json.loads(text, parse_constant=bad)


def test_item2_json_is_json_and_outputs_need_their_folder(env):
    """NaN (a target's pitch outside its pass) printed as a truncated, non-JSON document."""
    doc = _strict_json(_ok(env.run(["attitude", "--ephemeris", "{OEM}", "--step-s", "60", "--targets", "{TARGETS}",
                                    "--format", "json"])).out)
    assert doc["rows"] and any(r["pitch_arcsec"] is None or isinstance(r["pitch_arcsec"], float) for r in doc["rows"])
    res = env.run(["export", "ephemeris", "--warehouse", "{WH}", "--satellite", "{SAT}", "-o", "nodir/x.csv"], memo=False)
    _check_refused(env, res, ["--output"])


def test_item3_one_file_several_satellites(env):
    """The dedupe key is the file and what was taken from it: G02 after G01 of the same SP3 is stored."""
    wh = "{ROOT}/multi".replace("{ROOT}", str(env.root))
    r1 = _ok(env.run(["ingest", "--warehouse", wh, "--satellite", "G01", "--format", "json", "{SP3M}"], memo=False))
    r2 = _ok(env.run(["ingest", "--warehouse", wh, "--satellite", "G02", "--format", "json", "{SP3M}"], memo=False))
    r3 = _ok(env.run(["ingest", "--warehouse", wh, "--satellite", "G01", "--format", "json", "{SP3M}"], memo=False))
    assert [json.loads(r.out)[0]["status"] for r in (r1, r2, r3)] == ["accepted", "accepted", "duplicate"]
    assert json.loads(r2.out)[0]["object_ids"] == "G02"
    files = [k for k, (is_dir, *_) in r3.changed.items() if not is_dir]
    assert files and all("/ingest_log/" in k or k.endswith("catalog.duckdb") or "lock" in k for k in files), files
    rows = json.loads(_ok(env.run(["sql", "--warehouse", wh, "--format", "json", "SELECT object_id, count(*) AS n "
                                   "FROM ephemeris GROUP BY object_id ORDER BY object_id"], memo=False)).out)
    assert [r["object_id"] for r in rows] == ["G01", "G02"] and min(r["n"] for r in rows) > 0


def test_item4_verify_uses_the_warehouse_it_is_given(env):
    res = env.run(["verify", "--warehouse", "/nonexistent", "{REL}"], memo=False)
    _check_refused(env, res, ["--warehouse"])
    assert "verified" not in res.out
    ok = _ok(env.run(["verify", "--warehouse", "{WH}", "{REL}"], memo=False))
    assert ok.out.splitlines()[0] == f"warehouse {Path(env.paths['WH']).resolve()}" and "release verified" in ok.out
    # a copy of a release folder outside any warehouse, without --warehouse: ./warehouse is not one
    _check_refused(env, env.run(["verify", "{REL}"], memo=False), ["--warehouse"])
    # a release inside a warehouse: that warehouse, named
    inside = Path(env.paths["WH"]) / "release" / "2020-06-01"
    inside.mkdir(parents=True, exist_ok=True)
    shutil.copy(Path(env.paths["REL"]) / "manifest.json", inside / "manifest.json")
    ok = _ok(env.run(["verify", str(inside)], memo=False))
    assert ok.out.splitlines()[0] == f"warehouse {Path(env.paths['WH']).resolve()}"
    shutil.rmtree(inside.parent)


def test_item6_flags_that_did_nothing(env):
    _check_refused(env, env.run(["run", "--warehouse", "{TINY}", "--date", "2020-06-01", "--stage", "bogus"], memo=False),
                   ["--stage bogus"])
    # --warehouse before the nested sub-command is the one used (the default used to win)
    out = _ok(env.run(["export", "--warehouse", "{WH}", "ephemeris", "--satellite", "{SAT}"], memo=False)).out
    assert "# object_id:" in out
    every = _ok(env.run(["nodes", "--ephemeris", "{DAY}", "--format", "json"])).out
    late = _ok(env.run(["nodes", "--ephemeris", "{DAY}", "--start", "2020-06-02T00:00:00Z", "--format", "json"])).out
    assert 0 < len(json.loads(late)) < len(json.loads(every))
    assert all(r["epoch_utc"] >= "2020-06-02" for r in json.loads(late))


def test_item7_nonsense_is_refused_or_warned(env):
    iss = DATA / "ephemeris" / "oem" / "ISS.resampled.truncated.txt"
    res = env.run(["nodes", "--ephemeris", str(iss)], memo=False)
    _check_refused(env, res, ["too sparse"])
    res = env.run(["plan", "burns", "--delta-sma-m", "500000"], memo=False)
    _check_refused(env, res, ["spacecraft.fuel_kg"])
    assert "burn arc" in res.err
    # the README's example figures (Maneuver commands): 115.8 kg asked of 100 kg on board, a 3526° arc
    assert "115.8 kg" in res.err and "3526 deg" in res.err, res.err
    st = json.loads(Path(env.paths["STATE"]).read_text())
    for year, want in (("2035", "EOP: epochs pass the end of the table"), ("1950", "before 1960")):
        f = env.root / "inputs" / f"state{year}.json"
        f.write_text(json.dumps(dict(st, epoch_utc=year + st["epoch_utc"][4:])))
        res = env.run(["propagate", "--initial", str(f), "--duration-s", "60", "--step-s", "60", "--force-model", "{MODEL}"],
                      memo=False)
        assert res.tb is None and want in res.err, res
        assert all(ln.startswith("rgtops: ") for ln in res.err.splitlines() if ln.strip()), res   # no raw ERFA warning
    assert res.rc == 1


def test_item8_messages_point_the_right_way(env):
    res = env.run(["export", "ephemeris", "--warehouse", "{WH}", "--satellite", "{SAT}", "--start", "2021-01-01T00:00:00Z"],
                  memo=False)
    _check_refused(env, res, ["stored"])
    assert "objects: none" not in res.err
    f = env.root / "inputs" / "state_r2.json"
    f.write_text(json.dumps(dict(json.loads(Path(env.paths["STATE"]).read_text()), r_m=[7.0e6, 1.0])))
    _check_refused(env, env.run(["propagate", "--initial", str(f), "--duration-s", "60", "--step-s", "60"], memo=False),
                   ["r_m must be a list of 3 numbers"])


def test_item9_table_output_keeps_the_digits(env):
    """`epoch_tt_s 8.31e+07` in a table: now 12 significant figures (a millisecond at 6e8 s)."""
    res = _ok(env.run(["nodes", "--ephemeris", "{DAY}", "--format", "table"]))
    csv_rows = _ok(env.run(["nodes", "--ephemeris", "{DAY}", "--format", "csv"])).out.splitlines()
    exact = float(csv_rows[1].split(",")[5])
    shown = float(res.out.splitlines()[2].split()[5])
    assert abs(shown - exact) < 1e-3   # s: 12 significant figures of ~6.4e8 s
