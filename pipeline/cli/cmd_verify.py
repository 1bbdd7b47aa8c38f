"""``rgtops verify DIR/release/DATE [--warehouse W]`` — re-parse and re-verify every released file against
its manifest and the stored truth of a warehouse; non-zero on any mismatch.

The warehouse is ``--warehouse`` when given; otherwise the folder holding the release
(``DIR`` of ``DIR/release/DATE``) when that is a warehouse, else ``./warehouse``. It must be an existing
warehouse (a typo is an error); the first line printed names the one used.
"""
from __future__ import annotations

from pathlib import Path

from pipeline.cli import DEFAULT_WAREHOUSE, UserError, is_warehouse, require_warehouse
from pipeline.release import verify_release


def register(sub, common) -> None:
    p = sub.add_parser("verify", parents=[common], help="re-verify a release folder against its manifest")
    p.add_argument("release_dir", help="DIR/release/YYYY-MM-DD")
    p.set_defaults(func=run)


def run(args) -> int:
    d = Path(args.release_dir)
    if not d.is_dir():
        raise UserError(f"{d}: not a release folder (no such folder)")
    if not (d / "manifest.json").is_file():
        raise UserError(f"{d}: not a release folder (no manifest.json)")
    if not args.warehouse_given:
        home = d.resolve().parent.parent
        args.warehouse = str(home) if is_warehouse(home) else DEFAULT_WAREHOUSE
    wh = require_warehouse(args, "verify")
    print(f"warehouse {Path(wh).resolve()}")
    ok, lines = verify_release(d, wh)
    for line in lines:
        print(line)
    print("release verified" if ok else "release FAILED verification")
    return 0 if ok else 1
