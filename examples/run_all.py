"""Runs every example: each Python script (with a PNG path to draw into) and
each scene file through `dahm solve scene.toml --plot` (a scene with a
[plan] table through `dahm plan scene.toml --plot`). Exits non-zero if one
fails. CI runs it: `python examples/run_all.py`."""

import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).parent
SKIP = {"run_all.py", "make_assets.py"}


def command(scene: Path) -> str:
    """`plan` for a scene with a [plan] table, else `solve`."""
    return "plan" if "\n[plan]" in scene.read_text(encoding="utf-8") else "solve"


def main() -> int:
    failed = []
    with tempfile.TemporaryDirectory() as out:
        runs = [
            [sys.executable, str(p), str(Path(out) / f"{p.stem}.png")]
            for p in sorted(HERE.glob("*.py"))
            if p.name not in SKIP
        ]
        runs += [
            [sys.executable, "-m", "dahm", command(p), str(p), "--plot", str(Path(out) / f"{p.stem}.png")]
            for p in sorted(HERE.glob("*.toml"))
        ]
        for cmd in runs:
            print("$", " ".join(Path(c).name if i else "python" for i, c in enumerate(cmd)), flush=True)
            if subprocess.run(cmd).returncode != 0:
                failed.append(cmd[-3] if cmd[1] == "-m" else cmd[1])
    print(f"{len(runs) - len(failed)} of {len(runs)} examples ran" + (f"; failed: {failed}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
