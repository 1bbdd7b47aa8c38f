"""``rgtops verify DIR/release/DATE`` — re-parse and re-verify every released file; non-zero on mismatch."""
from __future__ import annotations

from pathlib import Path

from pipeline.cli import UserError
from pipeline.release import verify_release


def register(sub, common) -> None:
    p = sub.add_parser("verify", parents=[common], help="re-verify a release folder against its manifest")
    p.add_argument("release_dir", help="DIR/release/YYYY-MM-DD")
    p.set_defaults(func=run)


def run(args) -> int:
    d = Path(args.release_dir)
    if not d.is_dir():
        raise UserError(f"{d} is not a release folder")
    ok, lines = verify_release(d)
    for line in lines:
        print(line)
    print("release verified" if ok else "release FAILED verification")
    return 0 if ok else 1
