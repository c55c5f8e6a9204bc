"""`affine_bake bake …`: a texture bake of one object from the command line."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..aa_core import BAKE_METHODS
from ..shader_nodes.errors import BakeInputError
from .errors import EXIT_FAILURE, EXIT_OK, BadInput
from .terminal import open_blend_safely, run_in_terminal


def add_parser(sub) -> None:
    bake = sub.add_parser("bake", help="bake a material of an object into textures")
    bake.add_argument("blend", nargs="?", help=".blend file (omit inside `blender -b FILE -c`)")
    bake.add_argument("--object", action="append", default=[],
                      help="name of the mesh object (several: one job, OUT/<object>/ each)")
    bake.add_argument("--all", action="store_true",
                      help="bake every mesh object with a material, each into OUT/<object>/")
    bake.add_argument("--material", help="material to bake (default: the active one)")
    bake.add_argument("--target", default="emit", help='emit, pbr, or "Node Name:Input Name"')
    bake.add_argument("--resolution", default="auto", help="texture size N (N×N) or auto")
    bake.add_argument("--tolerance", type=float, default=1.0 / 256.0)
    bake.add_argument("--method", choices=BAKE_METHODS, default="aa")
    bake.add_argument("--samples", type=int, default=16, help="samples per texel for mc")
    bake.add_argument("--max-depth", type=int,
                      help="deepest refinement level, leaf edge 2^-N of the UV square "
                           "(default: 1/8 texel, deeper where texels stay over the tolerance, "
                           "to 1/64 texel)")
    bake.add_argument("--max-regions", type=int, default=4_000_000,
                      help="region evaluations per map before refinement stops")
    bake.add_argument("--margin", type=int, default=16)
    add_jobs_argument(bake, "refining tiles")
    bake.add_argument("--scheduler", metavar="ADDRESS",
                      help="refine tiles on the Dask cluster of this scheduler (e.g. "
                           "tcp://10.0.0.5:8786; needs `pip install distributed`)")
    bake.add_argument("--uv-map", help="UV map to bake into (default: the active render one)")
    bake.add_argument("--out", required=True, help="output folder")
    bake.add_argument("--pack", metavar="PRESET|R=MAP,G=MAP,B=MAP[,A=MAP]",
                      help="also pack maps into one image: gltf or unreal (ORM), hdrp (mask "
                           "map), or a map name, NAME.r, 1-NAME or a number per channel")
    bake.add_argument("--bits", default="8", metavar="8|16|half|float",
                      help="bit depth: 8/16-bit PNG, half/float EXR; for all maps or per map "
                           "as MAP=BITS,... (the packed map is 'packed')")
    bake.add_argument("--normal-convention", choices=("opengl", "directx"), default="opengl",
                      help="normal map green channel: up (OpenGL, Blender) or down (DirectX)")
    bake.add_argument("--apply", choices=("slot", "duplicate"),
                      help="then create the baked material on the object's slots or on a "
                           "duplicate object, and save the .blend as NAME_baked.blend (over "
                           "the file itself with --overwrite)")
    bake.add_argument("--export-gltf", metavar="FILE.glb",
                      help="then export the object with the baked material through Blender's "
                           "glTF exporter (textures embedded; a PBR bake packs glTF ORM)")
    bake.add_argument("--overwrite", action="store_true", help="replace existing outputs")
    bake.add_argument("--preview", action="store_true",
                      help="also render EEVEE (baked) beside Cycles (procedural) with PSNR")
    bake.add_argument("--quiet", action="store_true", help="no progress bar")
    bake.set_defaults(run=run)


def add_jobs_argument(parser, what: str) -> None:
    """--jobs, the processes of a bake (the `bake` and `lightfield` commands)."""
    parser.add_argument("--jobs", type=int, default=0,
                        help=f"processes {what} in parallel (default 0: one per core; 1: "
                             "this process alone)")


def parse_resolution(text: str) -> int | str:
    """"auto" or the size the flag names (its range is the request's to check)."""
    if text == "auto":
        return "auto"
    try:
        return int(text)
    except ValueError:
        raise BadInput(f"--resolution must be a size like 1024 or 'auto', not {text!r}") from None


def checked(request):
    """`request` once its validate() passed, its errors naming the flags (BadInput)."""
    try:
        request.validate(flag="--")
    except BakeInputError as exc:
        raise BadInput(str(exc)) from None
    return request


def request_from_args(args: argparse.Namespace, name: str):
    from ..jobs.texture import BakeRequest

    return checked(BakeRequest(
        object_name=name, material=args.material, target=args.target,
        resolution=parse_resolution(args.resolution), tolerance=args.tolerance,
        method=args.method, samples=args.samples, max_depth=args.max_depth,
        max_regions=args.max_regions, margin=args.margin,
        out_dir=str(Path(args.out).resolve()), overwrite=args.overwrite,
        uv_map=args.uv_map, jobs=args.jobs, scheduler=args.scheduler, packing=args.pack,
        bits=args.bits, normal_convention=args.normal_convention,
    ))


def _gltf_path(args: argparse.Namespace) -> Path | None:
    """The --export-gltf file, checked before any work."""
    from ..blender.gltf import GltfExportError, gltf_file

    if not args.export_gltf:
        return None
    try:
        path = gltf_file(args.export_gltf)
    except GltfExportError as exc:
        raise BadInput(str(exc)) from None
    if path.exists() and not args.overwrite:
        raise BadInput(f"{path} exists; pass --overwrite to replace it")
    if not path.parent.is_dir():
        raise BadInput(f"--export-gltf: the folder {path.parent} does not exist")
    return path


def run(args: argparse.Namespace, blend_already_open: bool = False) -> int:
    """The `bake` command: exit 0 on success, 2 on bad input, 1 on failure."""
    if not (args.object or args.all):
        raise BadInput("bake: give --object NAME (several times for several objects) or --all")
    from ..jobs.texture import BakeInputError, TextureBakeJob

    if not blend_already_open:
        if not args.blend:
            raise BadInput("bake: give the .blend file to open")
        open_blend_safely(args.blend)
    objects = _objects(args)
    if args.all or len(objects) > 1:
        return _run_batch(args, objects)
    request = request_from_args(args, objects[0])
    saved = _apply_path(args) if args.apply else None
    gltf = _gltf_path(args)
    if gltf is not None:
        _pack_for_gltf(request)
    try:
        job = TextureBakeJob(request)
    except BakeInputError as exc:
        raise BadInput(str(exc)) from None
    if gltf is not None:
        _refuse_udim_gltf(job.tiles)
    outcome = run_in_terminal(job, args.quiet)
    if outcome is None:
        return EXIT_FAILURE
    if outcome.error:
        raise BadInput(outcome.error)
    if args.preview:
        _preview(job, outcome, Path(request.out_dir))
    print(outcome.summary)
    for key, path in sorted(outcome.stats.get("files", {}).items()):
        print(f"  {key}: {path}")
    if gltf is not None:  # before --apply: the export applies the PNGs to the object itself
        _export(job, outcome, gltf)
    if saved is not None:
        _apply(job, outcome, args.apply, saved)
    return EXIT_OK


def _pack_for_gltf(request) -> None:
    """A PBR bake exported to glTF packs glTF ORM (the metallicRoughness texture glTF
    reads) unless the request packs otherwise."""
    if request.target == "pbr" and request.packing is None:
        request.packing = "gltf"


def _refuse_udim_gltf(tiles: tuple) -> None:
    from ..blender.gltf import GltfExportError, refuse_udim

    try:
        refuse_udim(tiles)
    except GltfExportError as exc:
        raise BadInput(str(exc)) from None


def _export(job, outcome, path: Path) -> None:
    from ..blender.gltf import GltfExportError, export_gltf

    try:
        export_gltf(job.obj, outcome.stats, path)
    except GltfExportError as exc:
        raise BadInput(str(exc)) from None
    print(f"  glTF: {path}")


def _objects(args: argparse.Namespace) -> list[str]:
    from ..jobs.batch import baked_objects

    if args.all:
        if args.object:
            raise BadInput("give --object NAME (as often as needed) or --all, not both")
        objects = baked_objects()
        if not objects:
            raise BadInput("--all: the file has no mesh object with a material")
        return objects
    return args.object


def _run_batch(args: argparse.Namespace, objects: list[str]) -> int:
    """Several objects: one job, each into OUT/<object>/ (--export-gltf names a folder for
    <object>.glb files); exit 1 when any entry failed."""
    from ..blender.gltf import GLTF_SUFFIXES
    from ..jobs.batch import BatchJob, entries_for

    if args.apply:
        raise BadInput("--apply takes one object; apply a batch's bakes one by one")
    export = None
    if args.export_gltf:
        export = Path(args.export_gltf).resolve()
        if export.suffix.lower() in GLTF_SUFFIXES:
            raise BadInput("with several objects, --export-gltf names a folder: each object "
                           "goes to FOLDER/<object>.glb")
        export.mkdir(parents=True, exist_ok=True)
    template = request_from_args(args, objects[0])
    if export is not None:
        _pack_for_gltf(template)
    entries = entries_for(objects, template, template.out_dir,
                          str(export) if export else None)
    return run_batch(BatchJob(entries), args.quiet)


def run_batch(job, quiet: bool) -> int:
    """Run a BatchJob in the terminal and report each entry; 0 when all succeeded."""
    outcome = run_in_terminal(job, quiet)
    if outcome is None:
        return EXIT_FAILURE
    print(outcome.summary)
    for entry in outcome.stats["entries"]:
        line = entry["summary"] if entry["ok"] else f"FAILED: {entry['error']}"
        print(f"  {entry['object']}: {line}")
    return EXIT_OK if all(e["ok"] for e in outcome.stats["entries"]) else EXIT_FAILURE


def _apply_path(args: argparse.Namespace) -> Path:
    """Where --apply saves the file, checked before any work."""
    import bpy

    from ..blender.apply import ApplyError, saved_blend_path

    try:
        return saved_blend_path(args.blend or bpy.data.filepath, args.overwrite)
    except ApplyError as exc:
        raise BadInput(str(exc)) from None


def _apply(job, outcome, assign: str, path: Path) -> None:
    from ..blender.apply import ApplyError, apply_bake, save_blend

    try:
        done = apply_bake(job.obj, outcome.stats, outcome.images, assign.upper())
    except ApplyError as exc:
        raise BadInput(str(exc)) from None
    save_blend(path)
    print(f'  baked material: "{done.material.name}" on "{done.object.name}", saved {path}')


def _preview(job, outcome, out_dir: Path) -> None:
    import bpy

    from ..blender import render

    images, _ = outcome.preview_inputs()
    path = out_dir / "preview_eevee_vs_cycles.png"
    value = render.side_by_side(bpy.context.scene, job.obj, images, path, job.request.uv_map)
    outcome.stats.setdefault("files", {})["comparison"] = str(path)
    outcome.stats["preview_psnr_db"] = value
    print(f"EEVEE (baked) vs Cycles (procedural): PSNR {value:.1f} dB -> {path}")


