"""A CAD mesh as an obstacle in 3D: load an STL, solve the 3-RPS manipulator
around it with exact collision, and draw it in 3D with the yz projection
(Figure 12 style).

    python examples/mesh_3d.py [out.png]
"""

import sys
from pathlib import Path

import numpy as np

import dahm

HERE = Path(__file__).parent
m = dahm.Manipulator.rps(20)
pose = np.eye(4)
pose[:3, 3] = [0.0, 0.25, 0.55]
bracket = dahm.Mesh.load(HERE / "bracket.stl", pose=pose)
print(f"bracket.stl: {len(bracket.vertices)} vertices, {len(bracket.triangles)} triangles")
obstacles = dahm.Obstacles([bracket, dahm.Ball(0.1, [0.0, -0.3, 0.8])], n=64, half_size=m.l_max)

frames, _ = dahm.real_targets(m, obstacles, count=3, seed=2, collision="exact")
for k, target in enumerate(frames):
    sol = dahm.solve(m, target, obstacles, seed=k, collision="exact")
    print(f"target {k}: error {sol.error:.4f}, status {sol.status}, collision-free {sol.collision_free}")

if len(sys.argv) > 1:
    ax = dahm.plot.draw(m, sol.config, obstacles, frames[-1], title="3-RPS beside a mesh")
    dahm.plot.save(ax, sys.argv[1])
    print("wrote", sys.argv[1])
