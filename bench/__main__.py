"""``python -m bench`` (``make bench``): run the quick benchmarks one after another; long ones on request.

    python -m bench            # ingest, space weather, nodes, propagate (1 day), roll, attitude, maneuvers, batch
    python -m bench --all      # plus the 230-day propagation, control full cycle, campaigns, backfill
"""
import subprocess
import sys
from pathlib import Path

QUICK = ["bench_ingest.py", "bench_spaceweather.py", "bench_nodes.py", "bench_roll.py", "bench_attitude.py",
         "bench_maneuvers.py", "bench_batch.py"]
LONG = ["bench_propagate.py", "bench_control.py", "bench_campaign.py", "bench_backfill.py"]

here = Path(__file__).parent
for name in QUICK + (LONG if "--all" in sys.argv else []):
    print(f"\n===== {name}", flush=True)
    subprocess.run([sys.executable, str(here / name)], check=False)
