"""Generate the STL of a conical concavo-convex bead (Fig. S1).

    python3 bead_meshes/generate.py --cone-angle 40 --out bead40.stl
    python3 bead_meshes/generate.py --config study.toml --edge-radius 0.5 --out b.stl

Male cone in front (+x), matching female cone behind, the bore along the x
axis, edges rounded to the edge radius when it is above zero.  Units of the
STL: millimetres.  Geometry keys are those of the configuration (bead.*);
command-line options override the file, which overrides the seed defaults.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ccpj import config as C  # noqa: E402
from ccpj.bead_geometry import BeadGeometry  # noqa: E402
from ccpj.bead_mesh import DEFAULT_AZIMUTHAL_SEGMENTS, bead_mesh, signed_volume, write_stl  # noqa: E402
from ccpj.cli import run_main  # noqa: E402

OPTION_KEYS = {
    "cone_angle": "bead.cone_angle_deg",
    "outer_diameter": "bead.outer_diameter_mm",
    "inner_diameter": "bead.inner_diameter_mm",
    "length": "bead.length_mm",
    "edge_radius": "bead.edge_radius_mm",
}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cone-angle", type=str, help="cone angle, deg (0, 90]; 90 = flat bead")
    ap.add_argument("--outer-diameter", type=str, help="outer diameter Do, mm")
    ap.add_argument("--inner-diameter", type=str, help="bore diameter Di, mm")
    ap.add_argument("--length", type=str, help="bead length L, mm")
    ap.add_argument("--edge-radius", type=str, help="edge radius Rp, mm (0 = sharp)")
    ap.add_argument("--resolution", type=int, default=DEFAULT_AZIMUTHAL_SEGMENTS,
                    help=f"azimuthal segments (default {DEFAULT_AZIMUTHAL_SEGMENTS})")
    ap.add_argument("--config", type=Path, help="TOML configuration whose bead.* keys give the geometry")
    ap.add_argument("--out", type=Path, required=True, help="STL file to write")
    args = ap.parse_args(argv)
    overrides = {key: getattr(args, opt) for opt, key in OPTION_KEYS.items() if getattr(args, opt) is not None}
    cfg = C.load(args.config, overrides, overrides_origin="command line")
    if args.resolution < 3:
        raise C.ConfigError(f"--resolution = {args.resolution}: must be >= 3 azimuthal segments")
    geom = BeadGeometry.from_config(cfg)
    verts, tris = bead_mesh(geom, args.resolution)
    write_stl(args.out, verts, tris)
    vol = signed_volume(verts, tris)
    print(f"wrote {args.out}: {len(tris)} triangles, volume {vol * 1e9:.2f} mm3 "
          f"(closed form for sharp edges {geom.volume_sharp() * 1e9:.2f} mm3), cone depth {geom.cone_depth * 1e3:.3f} mm")
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
