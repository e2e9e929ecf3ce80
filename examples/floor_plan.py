"""A floor plan image as the obstacle grid (dark pixels are walls; image
columns are x, rows are y from the bottom), one pixel per cell.

    python examples/floor_plan.py [out.png]

draws the last answer over the whole plan (the outer corridor's walls too).
"""

import sys
from pathlib import Path

import dahm

HERE = Path(__file__).parent
m = dahm.Manipulator.vgt(20)
grid = dahm.ObstacleGrid.from_image(HERE / "floor_plan.png", half_size=m.l_max)
print(grid)
frames, _ = dahm.real_targets(m, grid, count=3, seed=4)
for k, target in enumerate(frames):
    sol = dahm.solve(m, target, grid, seed=k)
    print(f"target {k}: error {sol.error:.4f}, status {sol.status}, loops {sol.loops}")

if len(sys.argv) > 1:
    dahm.plot.save(dahm.plot.draw(m, sol.config, grid, frames[-1], title="floor plan"), sys.argv[1])
    print("wrote", sys.argv[1])
