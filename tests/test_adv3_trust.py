"""Findings of the third adversarial run (issue 20) that are not the
viewer's own (tests/test_view.py has those): the CLI's page of a track that
stopped, and messages that say what is wrong in the user's terms."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import dahm
from dahm.cli import main

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def test_dahm_plan_writes_the_page_of_a_track_that_stopped(tmp_path, capsys):
    """A track whose plan search ran out at a target (limit = 3) is a result:
    the page is written and the exit status is 1, as with --plot; the
    verdict counts only the targets planned."""
    pytest.importorskip("plotly")
    text = (EXAMPLES / "plan_2d.toml").read_text().replace("[plan]\n", "[plan]\nlimit = 3\n")
    scene = tmp_path / "stops.toml"
    scene.write_text(text)
    page = tmp_path / "stops.html"
    assert main(["plan", str(scene), "--html", str(page), "--cdn"]) == 1
    out, err = capsys.readouterr()
    assert err == "" and f"wrote {page}" in out and page.stat().st_size > 0
    track = dahm.load_scene(scene).run_plan()
    planned = sum(p.status == "ok" for p in track.plans)
    assert track.status == "no-plan" and planned < len(track.plans)
    assert f"status no-plan; {planned} of {track.n_targets} targets planned" in out
    assert "NOT REACHED" in page.read_text()


@pytest.mark.parametrize(
    ("corners", "says"),
    [
        ([[[0, 0], [1, 0], [0]]], r"^corners\[0\]\[2\] has 1 coordinate, expected 2$"),
        ([[[0, 0], [1, 0], []]], r"^corners\[0\]\[2\] has 0 coordinates, expected 2$"),
        ([[[0, 0], [1, 0, 2], [0, 1]]], r"^corners\[0\]\[1\] has 3 coordinates, expected 2$"),
        ([[[0, 0], [1, 0], 5]], r"^corners\[0\]\[2\] must be a point of 2 coordinates, got 5$"),
    ],
)
def test_ragged_corners_name_the_point(corners, says):
    """from_table's ragged corner lists name the first point of another
    length, not NumPy's "inhomogeneous shape" text."""
    with pytest.raises(dahm.InvalidInputError, match=says):
        dahm.Module.from_table([np.eye(3)], corners)


def test_ragged_corners_in_3d_name_the_point():
    with pytest.raises(dahm.InvalidInputError, match=r"^corners\[1\]\[0\] has 2 coordinates, expected 3$"):
        dahm.Module.from_table([np.eye(4)] * 2, [np.zeros((4, 3)), [[0, 0], [0, 0, 1], [1, 0, 0], [0, 1, 0]]])
