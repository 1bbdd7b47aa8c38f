"""Release folders and their manifests; ``rgtops verify`` re-checks them.

``release/<date>/`` holds only products that passed verification (hard links to the files in
``products/<date>/``, so each is stored once), plus ``manifest.json``::

    {"date": ..., "satellite": ..., "config": {...mission config...}, "config_sha256": ...,
     "files": [{"name", "kind", "sha256", "crc32", "verification",
                "inputs": [{"table", "file", "sha256"}, ...]}, ...]}

``inputs`` is the transitive set of warehouse partitions the product was made from (the producing
stage's inputs, and the inputs of the same-day stages that produced those, from the ``runs`` table).
:func:`verify_release` re-reads every file: sha256 against the manifest, the load CRC, the kind's
verifier against the stored truth, and every named input's current sha256. Any mismatch is reported.
"""
from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

from pipeline.warehouse import Warehouse, atomic_write_bytes
from products import verify as pv


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def stage_inputs_closure(wh: Warehouse, date: str, stage: str) -> list[dict]:
    """Warehouse inputs behind a stage's outputs for ``date``, following same-day producing stages."""
    runs = [r for r in wh.read("runs", dates=[date]).to_pylist()] if wh.dates("runs") else []
    latest: dict[str, dict] = {}
    for r in runs:
        if r["status"] == "ok":
            latest[r["stage"]] = r
    from pipeline import runner

    producers = {}
    for mod in runner.available_stages():
        for t in mod.OUTPUTS:
            producers[t] = mod.NAME
    seen, out, todo = set(), {}, [stage]
    while todo:
        s = todo.pop()
        if s in seen or s not in latest:
            continue
        seen.add(s)
        for table, file, sha in json.loads(latest[s]["inputs_json"] or "[]"):
            out[(table, file)] = sha
            if producers.get(table) and producers[table] != s:
                todo.append(producers[table])
    return [{"table": t, "file": f, "sha256": s} for (t, f), s in sorted(out.items())]


def _link_or_copy(src: Path, dst: Path) -> None:
    """Hard-link a verified product into the release folder (each released file stored once: the
    product writers replace files atomically, so a re-rendered product gets a new inode and the release
    keeps the bytes it verified); a copy where links are not possible (another file system)."""
    import os

    try:
        os.link(src, dst)
    except OSError:
        shutil.copyfile(src, dst)


def build_release(wh: Warehouse, date: str, satellite: str, verified: list[tuple[Path, pv.Verification]],
                  config: dict | None = None) -> Path:
    """Link (or copy) verified products into ``release/<date>/`` (replacing what was there) with a manifest that
    also records the mission config the products were verified with."""
    rel = wh.root / "release" / date
    staging = wh.root / "release" / f".staging-{date}"
    if staging.exists():
        shutil.rmtree(staging)
    staging.mkdir(parents=True)
    files = []
    for path, ver in sorted(verified, key=lambda pv_: pv_[0].name):
        if not ver.ok:
            continue
        _link_or_copy(path, staging / path.name)
        files.append({"name": path.name, "kind": ver.kind, "sha256": _sha(path), "crc32": ver.crc32,
                      "verification": ver.message, "inputs": stage_inputs_closure(wh, date, ver.stage)})
    from pipeline import config as cfgmod

    manifest = {"date": date, "satellite": satellite, "files": files, "config": config,
                "config_sha256": cfgmod.config_hash(config) if config else None}
    atomic_write_bytes(staging / "manifest.json", json.dumps(manifest, indent=1, sort_keys=True).encode())
    old = wh.root / "release" / f".old-{date}"
    if rel.exists():
        if old.exists():
            shutil.rmtree(old)
        rel.rename(old)
    staging.rename(rel)
    if old.exists():
        shutil.rmtree(old)
    return rel


def _plain(name) -> bool:
    """A single file-name component: no separator, not '.'/'..', no NUL."""
    return isinstance(name, str) and 0 < len(name) <= 255 and "/" not in name and "\\" not in name \
        and "\x00" not in name and name not in (".", "..")


def _inside(rel) -> bool:
    """A relative path of plain components (``date=YYYY-MM-DD/part.parquet``)."""
    return isinstance(rel, str) and not rel.startswith("/") and all(_plain(p) for p in rel.split("/"))


def verify_release(release_dir: Path, warehouse: str | Path | None = None) -> tuple[bool, list[str]]:
    """Re-verify a release folder against ``warehouse`` (default: the folder holding ``release/``, i.e.
    ``release_dir/../..``). Returns (all good, report lines)."""
    release_dir = Path(release_dir).resolve()
    lines: list[str] = []
    ok = True
    manifest_path = release_dir / "manifest.json"
    try:
        manifest = json.loads(manifest_path.read_text())
    except (OSError, ValueError) as exc:
        return False, [f"FAIL manifest: cannot read {manifest_path}: {exc}"]
    wh = Warehouse(Path(warehouse) if warehouse is not None else release_dir.parent.parent)
    date = manifest.get("date", release_dir.name)
    listed = {f["name"] for f in manifest.get("files", [])}
    for extra in sorted(p.name for p in release_dir.iterdir() if p.name != "manifest.json" and p.name not in listed):
        ok = False
        lines.append(f"FAIL {extra}: in the release folder but not in the manifest")
    for entry in manifest.get("files", []):
        if not _plain(entry.get("name")) or any(not _plain(i.get("table")) or not _inside(i.get("file"))
                                                 for i in entry.get("inputs", [])):
            ok = False  # a tampered manifest must not make verify read files outside the warehouse
            lines.append(f"FAIL {str(entry.get('name'))[:80]!r}: file or input name is not a plain name "
                         "inside the release/warehouse")
            continue
        path = release_dir / entry["name"]
        if not path.exists():
            ok = False
            lines.append(f"FAIL {entry['name']}: listed in the manifest but missing")
            continue
        sha = _sha(path)
        if sha != entry["sha256"]:
            ok = False
            lines.append(f"FAIL {entry['name']}: sha256 {sha[:16]}… differs from the manifest {entry['sha256'][:16]}…")
            continue
        if path.suffix == ".load":
            text = path.read_bytes()
            stated = pv.load_crc(text.decode("ascii", "replace"))
            body_end = text.rfind(b"CRC32")
            actual = pv.crc32_hex(text[:body_end]) if body_end >= 0 else None
            if stated is None or stated != actual:
                ok = False
                lines.append(f"FAIL {entry['name']}: CRC trailer {stated} does not match the content ({actual})")
                continue
        ver = pv.verify_product(path, wh, date, manifest.get("config"))
        if not ver.ok:
            ok = False
            lines.append(f"FAIL {entry['name']}: {ver.message}")
            continue
        bad_inputs = []
        for inp in entry.get("inputs", []):
            p = wh.root / inp["table"] / inp["file"]
            if not p.exists():
                bad_inputs.append(f"{inp['table']}/{inp['file']} missing")
            elif _sha(p) != inp["sha256"]:
                bad_inputs.append(f"{inp['table']}/{inp['file']} changed")
        if bad_inputs:
            ok = False
            lines.append(f"FAIL {entry['name']}: inputs " + "; ".join(bad_inputs))
            continue
        lines.append(f"ok   {entry['name']}: sha256, {'CRC, ' if path.suffix == '.load' else ''}"
                     f"{len(entry.get('inputs', []))} inputs, {ver.message}")
    return ok, lines
