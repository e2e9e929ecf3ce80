"""The viewer: the paper's 2D case solved and its loop animated, a 3-RPS
answer among shapes, and a workspace map, each written as one
self-contained HTML page (open them in a browser; they need no network).

    python examples/view_answer.py [out.png]

The pages go into the folder of the path given (run_all.py passes one in a
temporary folder), else into a new temporary folder. Needs plotly
(pip install 'dahm[view]').
"""

import sys
import tempfile
from pathlib import Path

import numpy as np

import dahm

out = Path(sys.argv[1]).parent if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="dahm-view-"))

# The paper's VGT in the S-field: the loop of first collision, escaping and reconfiguration, step by step.
m = dahm.Manipulator.vgt(20)
grid = dahm.ObstacleGrid.s_field()
frames, _ = dahm.real_targets(m, grid, count=1, seed=7)
sol = dahm.solve(m, frames[0], grid, seed=7)
fig = dahm.view(m, sol, grid, title="the paper's VGT in the S-field")
print(f"{len(sol.trace)} steps, {len(fig.frames)} frames; status {sol.status}, error {sol.error:.4f}")
fig.write_html(out / "loop.html")

# A 3-RPS chain among shapes, tested exactly.
m3 = dahm.Manipulator.rps(20)
lift = np.eye(4)
lift[:3, 3] = [0.35, 0.0, 0.6]
shapes = [dahm.Box([0.1, 0.3, 0.05], lift), dahm.Ball(0.12, [-0.3, 0.2, 0.9])]
obstacles = dahm.Obstacles(shapes, n=48, half_size=m3.reach)
targets, _ = dahm.real_targets(m3, obstacles, count=1, seed=2, collision="exact")
answer = dahm.solve(m3, targets[0], obstacles, method="refine", collision="exact", seed=2)
fig3 = dahm.view(m3, answer, obstacles, collision="exact", title="3-RPS among shapes (refine)")
fig3.write_html(out / "rps.html")
fig3.write_html(out / "rps-cdn.html", include_plotlyjs="cdn")  # small, but needs a network to open

# Where a 6-module VGT can reach in the S-field: exact (8^6 configurations).
small = dahm.Manipulator.vgt(6)
ws = dahm.workspace(small, dahm.ObstacleGrid.s_field(n=32, half_size=small.reach), n=64)
dahm.view(small, ws, dahm.ObstacleGrid.s_field(n=32, half_size=small.reach)).write_html(out / "workspace.html")

for page in ("loop.html", "rps.html", "rps-cdn.html", "workspace.html"):
    path = out / page
    print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
