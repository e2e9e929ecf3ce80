"""Obstacles from shapes in 2D: what the paper's bounding-box test rejects
that the exact test allows, and a picture of the answer (Figure 11 style).

    python examples/shapes_2d.py [out.png]
"""

import sys

import numpy as np

import dahm

m = dahm.Manipulator.vgt(20)
c, s = np.cos(0.3), np.sin(0.3)
shapes = [
    dahm.Box([0.30, 0.05], pose=[[c, -s, 0.35], [s, c, 0.55], [0, 0, 1]]),
    dahm.Box([0.05, 0.25], pose=[[1, 0, -0.45], [0, 1, 0.45], [0, 0, 1]]),
    dahm.Ball(0.12, [-0.05, 1.05]),
    dahm.Polygon([(0.6, 0.2), (0.9, 0.2), (0.9, 0.5), (0.8, 0.5), (0.8, 0.3), (0.6, 0.3)]),
]
obstacles = dahm.Obstacles(shapes, n=80, half_size=m.l_max)
print(obstacles, "-", int(obstacles.grid.occupancy.sum()), "occupied cells")

frames, _ = dahm.real_targets(m, obstacles, count=5, seed=1, collision="exact")
for k, target in enumerate(frames):
    grid = dahm.solve(m, target, obstacles, seed=k)
    exact = dahm.solve(m, target, obstacles, seed=k, collision="exact")
    print(f"target {k}: grid error {grid.error:.4f} ({grid.status}), exact error {exact.error:.4f} ({exact.status}), "
          f"exactly free: {obstacles.first_collision(m, exact.config, collision='exact') is None}")

if len(sys.argv) > 1:
    ax = dahm.plot.draw(m, exact.config, obstacles, frames[-1], title="exact collision")
    dahm.plot.save(ax, sys.argv[1])
    print("wrote", sys.argv[1])
