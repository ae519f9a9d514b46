"""``lamina classify``: the nearest class of a closed mesh."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import typer

from .._lamina import read_mesh as lamina_read_mesh
from ..workspace import object_files
from ._app import app
from ._common import JSON_HELP, _bar, _fail, _guard, _json_result, _warn, out


@app.command()
@_guard
def classify(
    input: Optional[Path] = typer.Argument(None, help="a closed mesh, or a directory of object_NN.ply"),
    db: Path = typer.Option(..., "--db", help="class database (JSON); made by --build-db"),
    build_db: bool = typer.Option(False, "--build-db", help="build --db from the built-in objects (simulated noisy scans: 4 poses each alone, and two cluttered tables), or from --from, and exit"),
    from_: list[Path] = typer.Option([], "--from", help="with --build-db: `lamina batch` output folders (their labelled logs' closed objects), or one manifest (run through the closing into --batch-out first)"),
    batch_out: Optional[Path] = typer.Option(None, "--batch-out", help="with --from MANIFEST: where the batch writes"),
    engine: str = typer.Option("local", "--engine", help="with --from: local (a process pool) or ray"),
    workers: int = typer.Option(1, "--workers", min=1, help="with --from: parallel tasks"),
    address: Optional[str] = typer.Option(None, "--address", help="with --from and --engine ray: auto or HOST:PORT"),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Recognise objects: nearest example in a database of shape descriptors (geodesic-integral histogram, D2 shape distribution, size), with a score."""

    from ..classify import Database, builtin_database
    from ..classify import classify as run_classify

    if from_ and not build_db:
        _fail("--from goes with --build-db")
    if build_db:
        t0 = time.perf_counter()
        if from_:
            d = _from_batches(from_, batch_out, engine, workers, address)
        else:
            with _bar("scanning the built-in objects") as tick:
                d = builtin_database(progress=tick)
        d.save(db)
        out.print(f"wrote {db}: {len(d.examples)} examples of {', '.join(d.labels())} ({time.perf_counter() - t0:.1f} s)",
                  highlight=False)
        if as_json:
            _json_result("classify", {"database": db, "examples": len(d.examples), "labels": d.labels(), "results": []})
        return
    if input is None:
        _fail("give a mesh or a directory to classify (or --build-db)")
    if not db.exists():
        raise FileNotFoundError(2, "no such file", str(db))
    d = Database.load(db)
    files = [o.path for o in object_files(input)] if input.is_dir() else [input]
    if input.is_dir() and not files:
        raise FileNotFoundError(f"{input}: no object_NN.ply meshes")
    results = []
    for f in files:
        if not f.exists():
            raise FileNotFoundError(2, "no such file", str(f))
        v, fc = lamina_read_mesh(str(f))
        r = run_classify(v, fc, d)
        results.append({"file": f.name, **r})
    if as_json:
        _json_result("classify", {"results": results})
        return
    for r in results:
        out.print(f"{r['file']}: {r['label']} (score {r['score']:.3f}, distance {r['distance']:.3f})", highlight=False)


def _from_batches(sources: list[Path], batch_out: Optional[Path], engine: str, workers: int, address: Optional[str]):
    """The database of batches' labelled closed objects; a manifest is run through the
    closing into ``batch_out`` first."""
    from ..batch import build_database, read_manifest, run_batch

    dirs = list(sources)
    if len(sources) == 1 and sources[0].suffix.lower() == ".toml":
        if batch_out is None:
            _fail("--from MANIFEST needs --batch-out DIR (where the batch writes)")
        specs = read_manifest(sources[0])
        with _bar("batch: closing the logs") as tick:
            res = run_batch(specs, batch_out, ["close"], engine=engine, workers=workers, address=address,
                            progress=tick)
        for g in res.failed:
            _warn(f"{g['name']}: {g['error']} (left out)")
        dirs = [batch_out]
    elif batch_out is not None:
        _fail("--batch-out goes with --from MANIFEST")
    with _bar("describing the objects") as tick:
        return build_database(dirs, engine=engine, workers=workers, address=address, progress=tick)
