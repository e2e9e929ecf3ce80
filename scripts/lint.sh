#!/usr/bin/env bash
# Every static check CI runs, in one command (from anywhere in the checkout):
#   bash scripts/lint.sh
# (cargo fmt, clippy, rustdoc with warnings denied, the core's one-direction layering check, the list of panic
# sites, ruff, mypy, the extension's stub against the extension, and the Python package's import check)
# Needs cargo with rustfmt and clippy, and ruff and mypy (pip install -e '.[dev]', which also builds the
# extension that stubtest imports).
# Runs them all, then exits non-zero if any failed, naming them.
set -uo pipefail
cd "$(dirname "$0")/.."

failed=()
check() {
    echo "== $*"
    "$@" || failed+=("$*")
}

check cargo fmt --all --check
check cargo clippy --workspace --all-targets --quiet -- -D warnings
check env RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet
check python3 scripts/check_layers.py
# Every panic site of the Rust code outside tests is named, with why it cannot fire, in docs/algorithm.md §15.4.
check python3 scripts/check_panics.py
check ruff check python tests
check ruff format --check python tests
check mypy
# The stub of the compiled extension against the extension itself (needs the package built: pip install -e .).
check python3 -m mypy.stubtest dahm._core
# No import circle between the package's modules; imports at the top but for optional dependencies.
check python3 scripts/check_imports.py

if ((${#failed[@]})); then
    printf 'lint: failed: %s\n' "${failed[@]}" >&2
    exit 1
fi
echo "lint: all checks passed"
