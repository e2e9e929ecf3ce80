"""Writes the example assets: floor_plan.png (an 80 x 80 floor plan) and
bracket.stl (an L-shaped bracket, a closed mesh). Run once; both are in the
repository, so the examples do not need it."""

from pathlib import Path

import numpy as np

HERE = Path(__file__).parent


def floor_plan() -> np.ndarray:
    """White rooms, black walls: a room around the base with a door in its
    top wall, and an outer corridor wall with a gap (row 0 is the image top)."""
    img = np.ones((80, 80))
    img[14:17, 10:70] = 0  # top wall of the corridor (y high)
    img[14:60, 10:13] = 0  # left wall
    img[14:60, 67:70] = 0  # right wall
    img[22:25, 25:38] = 0  # inner room's top wall, a door from column 38 to 46
    img[22:25, 46:56] = 0
    img[22:40, 25:28] = 0  # inner room's walls, open at the bottom (the base is at row 40)
    img[22:40, 53:56] = 0
    return img


def bracket() -> tuple[np.ndarray, np.ndarray]:
    """An L-shaped prism: the L in the xz-plane extruded along y, 8 x 2 faces."""
    l_shape = np.array([(-0.15, -0.1), (0.15, -0.1), (0.15, -0.04), (-0.09, -0.04), (-0.09, 0.15), (-0.15, 0.15)])
    k = len(l_shape)
    vertices = np.array([(x, y, z) for y in (-0.12, 0.12) for x, z in l_shape])
    triangles = []
    # Caps: the L is (in x, z) counter-clockwise; seen from -y the near cap
    # is wound so that its normal points to -y.
    fan = [(0, 1, 2), (0, 2, 3), (0, 3, 4), (0, 4, 5)]
    for a, b, c in fan:
        triangles.append((a, b, c))  # near cap (y = -0.12)
        triangles.append((k + a, k + c, k + b))  # far cap (y = +0.12)
    for i in range(k):
        j = (i + 1) % k
        triangles += [(i, k + i, j), (j, k + i, k + j)]
    v, t = vertices, np.array(triangles)
    # Turn the whole mesh outwards if the fan above came out inward.
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    if np.einsum("ij,ij->i", a, np.cross(b, c)).sum() < 0:
        t = t[:, ::-1]
    return v, t


def write_stl(path: Path, vertices: np.ndarray, triangles: np.ndarray) -> None:
    with open(path, "w") as f:
        f.write("solid bracket\n")
        for tri in triangles:
            p = vertices[tri]
            n = np.cross(p[1] - p[0], p[2] - p[0])
            n = n / np.linalg.norm(n)
            f.write(f" facet normal {n[0]:.6f} {n[1]:.6f} {n[2]:.6f}\n  outer loop\n")
            for q in p:
                f.write(f"   vertex {q[0]:.6f} {q[1]:.6f} {q[2]:.6f}\n")
            f.write("  endloop\n endfacet\n")
        f.write("endsolid bracket\n")


if __name__ == "__main__":
    import matplotlib.image

    matplotlib.image.imsave(HERE / "floor_plan.png", floor_plan(), cmap="gray", vmin=0, vmax=1)
    write_stl(HERE / "bracket.stl", *bracket())
    print("wrote floor_plan.png and bracket.stl")
