"""``lamina grasps``: ranked parallel-jaw grasps per part."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .. import _lamina
from ._app import app
from ._common import (
    JSON_HELP,
    RERUN_FILE_HELP,
    RERUN_HELP,
    _bar,
    _done,
    _fail,
    _guard,
    _json_result,
    _viewer,
    _working,
    out,
)


@app.command()
@_guard
def grasps(
    input: Path = typer.Argument(..., help="a mesh (.ply/.obj/.stl), a `lamina parts` output (its labelled.ply or folder: grasps per part), or a directory of object_NN.ply (each avoids the others; per part where parts/object_NN/ from the pipeline or `lamina parts` lies there or beside it)"),
    out_file: Optional[Path] = typer.Option(None, "--out", help="grasps.json to write"),
    gripper: Optional[Path] = typer.Option(None, "--gripper", help="gripper TOML (default: Schunk PG 70; see --print-gripper)"),
    friction: float = typer.Option(0.4, "--friction", help="Coulomb friction coefficient μ"),
    table_z: Optional[float] = typer.Option(None, "--table-z", help="height of the table plane (base z, m); default: from a segment summary.json in the directory or the segment/ beside it, else none"),
    per_part: int = typer.Option(10, "--per-part", min=1, help="grasps kept per part"),
    density: float = typer.Option(500.0, "--density", help="object density, kg/m³ (for its weight)"),
    seed: int = typer.Option(0, "--seed", help="sampling seed"),
    print_gripper: bool = typer.Option(False, "--print-gripper", help="print the default gripper file and exit"),
    rerun: bool = typer.Option(False, "--rerun", help=RERUN_HELP),
    rerun_file: Optional[Path] = typer.Option(None, "--rerun-file", help=RERUN_FILE_HELP),
    as_json: bool = typer.Option(False, "--json", help=JSON_HELP),
) -> None:
    """Grasps for a parallel-jaw gripper: antipodal contacts within the friction cone, collision-free fingers and palm (object, other objects, table), ranked per part. Writes grasps.json (TCP pose in base coordinates, opening, part, score)."""
    from ..grasping import DEFAULT_GRIPPER, grasps_for_dir, plan_grasps, write_json

    if print_gripper:
        print(DEFAULT_GRIPPER, end="")
        return
    if out_file is None:
        _fail("--out grasps.json is required")
    kw = dict(friction=friction, per_part=per_part, density=density, seed=seed)
    if input.is_dir():
        with _bar("grasps") as tick:
            res = grasps_for_dir(input, gripper, table_z, progress=tick, **kw)
    else:
        if not input.exists():
            raise FileNotFoundError(2, "no such file", str(input))
        mesh: Path | tuple = input
        labels = None
        if input.suffix == ".ply" and b"comment lamina parts" in input.read_bytes()[:200]:
            from ..parts import read_labelled_ply

            v, f, labels = read_labelled_ply(input)
            mesh = (v, f)
        with _working("planning grasps"):
            r = plan_grasps(mesh, labels, (), gripper, table_z, **kw).to_dict()
        res = {"table_z": table_z, "gripper": r.pop("gripper"), "objects": [{"file": input.name, **r}]}
    write_json(res, out_file)
    vw = _viewer(rerun, rerun_file, "grasps", out_file.with_suffix(".rrd"))
    if vw is not None:
        gtext = Path(gripper).read_text() if gripper else None
        vw.grasps([gr for o in res["objects"] for gr in o["grasps"][:3]],
                  lambda opening: _lamina.gripper_boxes(opening, 0.0, gtext))
        _done(vw)
    for o in res["objects"]:
        g = o["grasps"]
        best = f"best score {g[0]['score']:.3f}, opening {1e3 * g[0]['opening']:.1f} mm" if g else "no grasp"
        out.print(f"{o['file']}: {len(g)} grasps ({o['antipodal']} antipodal pairs, {o['collision_free']} collision-free), "
                  f"mass {o['mass']:.3f} kg, {best}", highlight=False)
    out.print(f"wrote {out_file}", highlight=False)
    if as_json:
        _json_result("grasps", {"out": out_file, **res})
