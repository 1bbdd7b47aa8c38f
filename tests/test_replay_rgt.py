"""A replay's reference ground track set on a real orbit (issue 16 item 1, issue 14 item 3): the Jason-2
config's RGT set (``pipeline.replay.rgt_files``: the exact-repeat reference orbit stored in
``pipeline/missions/jason2.toml``, anchored on the first ascending node of the GRGS precise orbit
``grgja203.b08243.e08247.D_S.sp3``) is ingested beside that SP3 file, and the ``nodes`` stage measures
the real ascending nodes of 2008-09-01 against it. The truth is the precise orbit itself."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pipeline import config as cfgmod
from pipeline import replay as rp
from pipeline.ingest.base import IngestOptions
from pipeline.ingest.service import ingest_files
from pipeline.stages import nodes
from pipeline.stages.base import StageContext
from pipeline.warehouse import Warehouse

ROOT = Path(__file__).resolve().parents[1]
MISSION = ROOT / "pipeline" / "missions" / "jason2.toml"


@pytest.mark.slow
def test_jason2_replay_flies_against_its_rgt_set(data_dir, tmp_path):
    cfg = cfgmod.load_mission(MISSION)
    assert cfg["nodes"]["grid_reference"] == "rgt"
    sp3 = data_dir / "ephemeris" / "sp3" / "grgja203.b08243.e08247.D_S.sp3"
    wh = Warehouse(tmp_path / "wh")
    files = rp.rgt_files(cfg, tmp_path / "in")
    assert [p.name for p in files] == ["rgt_set.csv"]
    outs = ingest_files(wh, [sp3], IngestOptions(satellite="L27")) + ingest_files(wh, files, IngestOptions())
    assert [o.status for o in outs] == ["accepted", "accepted"], [o.reason for o in outs]
    res = nodes.run(StageContext("2008-09-01", cfg, wh, "L27"))
    assert res.status == "ok", res.message
    g = wh.read("ground_track_error", ["2008-09-01"])
    err = g.column("error_m").to_numpy(zero_copy_only=False)
    revs = g.column("rev").to_numpy(zero_copy_only=False)
    print(res.message, "revs", revs.min(), "..", revs.max())
    # 13 ascending nodes of the day on consecutive RGTs: revs 15..27 counted from RGT 1's node (the
    # file's first, 2008-08-30 21:18 UTC; about 12.8 revolutions a day)
    assert err.size == 13 and np.all(np.isfinite(err))
    assert revs[0] == 15 and np.all(np.diff(revs) == 1)
    # Measured -29..-6 m: RGT 1 sits on the file's first node (2008-08-30 21:18 UTC), so the error is the
    # real orbit's departure from the ideal exact repeat over the following 1-2 days (Jason-2 was kept
    # within ±1 km of its own reference). A wrong RGT (one DLONG = 2835 km off) or a grid shifted by one
    # revolution would show kilometres: the limit, 100 m, is 3x the largest measured.
    assert np.all(np.abs(err) < 100.0), err
