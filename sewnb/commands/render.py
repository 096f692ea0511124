"""``python -m sewnb render``: front/back images of the body and a garment (a draped mesh, or a
spec that is draped first) by ray casting; shaded, silhouette or normal map."""
from __future__ import annotations


def register(sub):
    p = sub.add_parser("render", help="render body + garment (front/back; shaded|silhouette|normal)")
    p.add_argument("garment", nargs="?", default=None,
                   help="a draped mesh (.ply/.obj) or a GarmentCode spec (.json, draped first); none: body only")
    p.add_argument("--out", required=True, help="output PNG path; views get _front/_back suffixes")
    p.add_argument("--size", type=int, default=256)
    p.add_argument("--mode", default="shaded", choices=["shaded", "silhouette", "normal"])
    p.add_argument("--views", default="front,back")
    p.add_argument("--body", default=None, help="mean_all (default), a measurements YAML or an OBJ body")
    p.set_defaults(func=run)


def run(args) -> int:
    import time
    from pathlib import Path

    import trimesh

    from ..core import config
    from ..core.errors import ConfigError
    from ..sim.body import load_body
    from ..sim.render import render, save_image

    config.setup(0, verbose=False)
    if not 1 <= args.size <= 8192:
        raise ConfigError(f"--size must be between 1 and 8192 pixels, got {args.size}")
    body = load_body(args.body)
    meshes = [body.mesh()]
    if args.garment:
        g = Path(args.garment)
        if not g.exists():
            raise ConfigError(f"garment not found: {g}", file=str(g))
        if g.suffix.lower() == ".json":
            from ..pattern.gcio import load_valid_pattern
            from ..sim.drape import drape_pattern

            gm, res = drape_pattern(load_valid_pattern(g), body, progress=True)
            v, f, _ = gm.welded(res.x)
            meshes.append(trimesh.Trimesh(v, f, process=False))
        else:
            try:
                mesh = trimesh.load(g, process=False, force="mesh")
            except Exception as e:  # noqa: BLE001 -- trimesh raises many kinds on a broken file
                raise ConfigError(f"not a readable mesh: {type(e).__name__}: {e}", file=str(g)) from e
            if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
                raise ConfigError("the file holds no triangles (an empty or broken mesh)", file=str(g))
            meshes.append(mesh)
    out = Path(args.out)
    for view in [v.strip() for v in args.views.split(",") if v.strip()]:
        t = time.time()
        img = render(meshes, view, args.size, args.mode)
        path = out.with_name(f"{out.stem}_{view}{out.suffix or '.png'}")
        save_image(img, path)
        print(f"{path}  ({args.size}x{args.size} {args.mode}, {time.time() - t:.2f} s)")
    return 0
