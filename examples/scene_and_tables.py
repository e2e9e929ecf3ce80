"""A scene file, and offline tables saved once: load a TOML scene, solve it,
then save the manipulator and the obstacles to .npz files and load them back
(the same answer, configuration for configuration).

    python examples/scene_and_tables.py
"""

import tempfile
from pathlib import Path

import numpy as np

import dahm

HERE = Path(__file__).parent
scene = dahm.load_scene(HERE / "boxes_and_balls_2d.toml")
sol = scene.solve()
print(f"{scene.path.name}: error {sol.error:.4f}, status {sol.status}, collision-free {sol.collision_free}")

with tempfile.TemporaryDirectory() as tmp:
    scene.manipulator.save(Path(tmp) / "arm.npz")
    scene.obstacles.save(Path(tmp) / "obstacles.npz")
    m = dahm.Manipulator.load(Path(tmp) / "arm.npz")
    obstacles = dahm.Obstacles.load(Path(tmp) / "obstacles.npz")
again = dahm.solve(m, scene.target, obstacles, **scene.options)
assert np.array_equal(again.config, sol.config)
print("saved and loaded tables give the same answer")
