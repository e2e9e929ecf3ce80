"""Adversarial run 8's findings that the lead fixed."""

from __future__ import annotations

import copy
import dataclasses
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import dahm
from dahm.plan import DEFAULT_LIMIT

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _dahm(*argv: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dahm", *argv], capture_output=True, text=True, timeout=120, cwd=cwd)


@pytest.mark.parametrize("argv", [["plan", "--bogus"], ["bench", "--seed", "3"], ["solve", "--bogus"]])
def test_an_unknown_flag_is_named_by_its_subcommand(argv):
    # H1: the top parser reported a subcommand's unknown flags, under `dahm --help`.
    r = _dahm(*argv)
    assert r.returncode == 2
    assert r.stderr.strip() == (
        f"dahm {argv[0]}: error: unrecognized arguments: {' '.join(argv[1:])} (see dahm {argv[0]} --help)"
    )


@pytest.mark.parametrize("name", ["boxes_and_balls_2d.toml", "plan_2d.toml", "plan_3d.toml"])
def test_scenes_compare_by_value(name):
    # H2: a scene's arrays made == raise NumPy's "truth value ... is ambiguous", or answer False.
    a = dahm.load_scene(EXAMPLES / name)
    for b in (dahm.load_scene(EXAMPLES / name), pickle.loads(pickle.dumps(a)), copy.deepcopy(a)):
        assert a == b and not a != b
    other = dahm.load_scene(EXAMPLES / ("plan_3d.toml" if name != "plan_3d.toml" else "plan_2d.toml"))
    assert a != other and a != 3
    with pytest.raises(TypeError, match="unhashable type: 'Scene'"):
        hash(a)


def test_a_scene_differs_when_one_option_or_start_does():
    a = dahm.load_scene(EXAMPLES / "plan_2d.toml")
    assert a.plan is not None
    start = a.plan.start.copy()
    start[0] = (start[0] + 1) % 8
    changed = dahm.scene.PlanSpec(start, a.plan.goal, a.plan.targets, a.plan.parallel, a.plan.limit, a.plan.margin)
    assert changed != a.plan
    assert dahm.scene.Scene(a.manipulator, a.obstacles, a.target, {**a.options, "seed": 99}, a.path, a.plan) != a


def test_a_save_that_cannot_create_its_file_names_that_file(tmp_path, monkeypatch):
    # H3: the error named the hidden temporary (<folder>/.dahm-<hex>.npz) the user never gave.
    real_open = os.open

    def refusing(path, *args, **kwargs):
        if os.path.basename(path).startswith(".dahm-"):
            raise PermissionError(13, "Permission denied", path)
        return real_open(path, *args, **kwargs)

    monkeypatch.setattr(os, "open", refusing)
    target = tmp_path / "arm.npz"
    with pytest.raises(PermissionError) as e:
        dahm.Manipulator.vgt(3).save(target)
    assert e.value.filename == str(target) and ".dahm-" not in str(e.value)


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root may write a read-only file")
def test_a_read_only_file_is_not_replaced(tmp_path):
    # H3: os.replace needs only the folder's write bit, so a file made read-only was replaced.
    target = tmp_path / "arm.npz"
    target.write_bytes(b"keep me")
    target.chmod(0o444)
    with pytest.raises(PermissionError, match="read-only"):
        dahm.Manipulator.vgt(3).save(target)
    assert target.read_bytes() == b"keep me"


def test_a_plan_undecided_below_its_limit_says_the_margin_is_why(tmp_path):
    # H4: every unproven no-plan was "undecided at --limit", also when the limit was never reached.
    scene = tmp_path / "s.toml"
    scene.write_text(
        '[manipulator]\nkind = "vgt"\nmodules = 6\n\n'
        "[plan]\nstart = [0,0,0,0,0,0]\ngoal = [1,1,1,1,1,1]\nmargin = 1e300\n"
    )
    last = _dahm("plan", str(scene)).stdout.strip().splitlines()[-1]
    tests = int(last.split(" tests;")[0].rsplit("; ", 1)[1])
    assert tests < DEFAULT_LIMIT
    assert "no plan at the margin 1e+300 given (plan.margin)" in last and "limit" not in last
    last = _dahm("plan", "--limit", "50").stdout.strip().splitlines()[-1]
    assert "undecided: the search stopped at its limit of 50 tests (--limit); 50 tests" in last


@pytest.mark.parametrize("dtype", ["m8[s]", "m8[ns]"])
def test_timedelta_configurations_are_refused(dtype):
    # H5: NumPy files timedelta64 under np.signedinteger, so such arrays passed as indices.
    m = dahm.Manipulator.vgt(6)
    c = np.zeros(6, dtype=dtype)
    for call in (lambda: m.forward(c), lambda: dahm.evaluate(m, np.eye(3), c[None]), lambda: dahm.plan(m, c, c)):
        with pytest.raises(dahm.DahmError, match="integer configuration indices, got dtype timedelta64"):
            call()
    with pytest.raises(dahm.DahmError, match="vertex indices"):
        dahm.Mesh(np.eye(3), np.zeros((1, 3), dtype=dtype))


@pytest.mark.parametrize("value", ["nan", "inf", "1e300"])
def test_target_flag_errors_name_the_flag(value):
    # H6: the frame's own check said "target has non-finite entries", naming no flag.
    r = _dahm("solve", "--target", "0.1", value, "0.2")
    assert r.returncode == 2 and r.stderr.startswith("dahm solve: error: --target has"), r.stderr


def test_too_many_states_in_an_array_are_refused_by_their_count():
    # H7: 2^21 states went through Python one by one (5 s) before the core counted them.
    # That it is refused by the core's count, not after a conversion, is what the message shows.
    ad = np.linspace(0.05, 0.075, 2**21)
    with pytest.raises(dahm.DahmError, match="at most 65536 configurations"):
        dahm.Module.vgt(ad=ad)
    assert dahm.Module.vgt(ad=np.array([0.05, 0.075])) == dahm.Module.vgt(ad=[0.05, 0.075])
    with pytest.raises(dahm.DahmError, match="got NaN"):
        dahm.Module.vgt(ad=np.array([0.05, np.nan]))


def test_a_track_whose_targets_are_not_its_answers_targets_is_refused():
    # H9: only the frames' shape was compared, so a track drawn at moved targets kept its errors.
    m = dahm.Manipulator.vgt(6)
    g = dahm.ObstacleGrid.s_field()
    frames, configs = dahm.real_targets(m, g, count=3, seed=1)
    t = dahm.track(m, frames, g, start=configs[0])
    assert dataclasses.replace(t, targets=frames[: len(t.solutions)].copy()) == t
    moved = frames[: len(t.solutions)].copy()
    moved[0, :2, 2] += 0.3
    with pytest.raises(dahm.DahmError, match=r"targets\[0\] is not solutions\[0\].target"):
        dataclasses.replace(t, targets=moved)


@pytest.mark.skipif(os.name != "posix", reason="symbolic links")
def test_a_save_through_a_symbolic_link_writes_the_file_it_names(tmp_path):
    # H3: os.replace put a new file in the link's place; the file it named kept its old content.
    real, link = tmp_path / "real.npz", tmp_path / "link.npz"
    dahm.Manipulator.vgt(3).save(real)
    link.symlink_to(real.name)
    dahm.Manipulator.vgt(5).save(link)
    assert link.is_symlink() and dahm.Manipulator.load(real).n_modules == 5


def test_timedelta_cell_indices_are_refused():
    # H5's class: a grid's cell centres took timedelta64 indices as integers.
    g = dahm.ObstacleGrid.s_field(dim=2, n=32)
    assert g.cell_center(np.array([0, 1])).shape == (2,)
    with pytest.raises(dahm.DahmError, match="integer cell indices"):
        g.cell_center(np.array([0, 1], dtype="m8[s]"))
