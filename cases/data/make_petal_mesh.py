"""Write cases/data/petal.obj: the mesh of the tutorial's petal (docs/your_scene.md).

It stands in for a mesh of your own (drawn in gmsh, Blender or from a traced
outline): a disk mesh (skfgrow.mesh.disk, 12 rings, 864 triangles) mapped onto
an obovate petal 1 m long along x (base at x = 0, tip at x = 1): a disk point
(X, Y) goes to x = (X + 1) / 2, y = Y w(x) / 2 with w rising from 0.18 m at
x = 0 to 0.6 m at x = 1, so the outline is at most 0.55 m wide (at x = 0.59, on the mesh).
The map is smooth with a positive Jacobian, so every triangle keeps its
orientation (normal +z).

    python cases/data/make_petal_mesh.py                          # cases/data/petal.obj
    python cases/data/make_petal_mesh.py --rings 24 --out petal24.obj   # 3456 triangles
"""
import argparse
from pathlib import Path

import meshio
import numpy as np

from skfgrow.mesh import disk

LENGTH, WIDTH, BASE_WIDTH = 1.0, 0.6, 0.18


def petal_points(p):
    """Disk (radius 1) points -> petal points: x = L (X + 1) / 2, y = Y w(x) / 2."""
    x = 0.5 * LENGTH * (p[:, 0] + 1.0)
    s = x / LENGTH
    width = BASE_WIDTH + (WIDTH - BASE_WIDTH) * np.sin(0.5 * np.pi * s) ** 0.5
    return np.column_stack([x, 0.5 * width * p[:, 1], np.zeros(len(p))])


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rings", type=int, default=12, help="rings of the disk mesh (6 rings^2 triangles)")
    parser.add_argument("--out", default=str(Path(__file__).with_name("petal.obj")), help="file to write")
    args = parser.parse_args()
    p, t = disk(1.0, args.rings)
    out = Path(args.out)
    meshio.write(out, meshio.Mesh(petal_points(p), [("triangle", t)]))
    print(f"{out}: {len(p)} vertices, {len(t)} triangles")
