#!/usr/bin/env bash
# All tests of lwa4, as CI runs them (.ci/run):
#   0. Self-contained: no tracked file refers to the `shared` folder beside the clone (the
#      reference shelf some machines have next to the checkout; git grep over the tracked
#      files), skipped with a message outside a git checkout (a source tarball);
#   1. Rust: cargo fmt --check, clippy (warnings are errors), cargo test, whole workspace;
#      the bounded fuzz job (crates/lwa4-fuzz, 1.2·10⁵ inputs, docs/robustness.md);
#      then the optional `live` feature of lwa4-sim and lwa4-cli (clippy, and the
#      websocket test);
#   2. Python: a virtualenv `.venv` at the repository root (created if missing) with what
#      crates/lwa4-py/requirements-test.txt lists, the module built in release and installed
#      by `pip install ./crates/lwa4-py` (the README's command), the stubs checked by
#      mypy.stubtest, and pytest on crates/lwa4-py/tests.
# Runs from any directory; needs cargo and python3 (>= 3.10) with venv, and PyPI access on
# the first run. PYTHON=/path/to/python3 picks the interpreter for a new .venv.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

# Each step prints the time elapsed since the start (bash's SECONDS).
step() { printf '\n==> [%dm%02ds] %s\n' $((SECONDS / 60)) $((SECONDS % 60)) "$*"; }

# A clone must stand on its own: nothing tracked may read `shared/` from the parent folder.
# The pattern and messages are written so that this script does not match itself.
step "no tracked file refers to the shared folder beside the clone"
if command -v git >/dev/null 2>&1 && [ "$(git rev-parse --show-prefix 2>/dev/null || echo none)" = "" ]; then
    set +e
    outside="$(git grep -n -I -e '\.\.[/]shared')"
    found=$?
    set -e
    case $found in
        0)
            printf '%s\n' "$outside" >&2
            echo "error: the tracked files above refer to ..[/]shared, outside the repository" >&2
            exit 1
            ;;
        1) echo "none" ;;
        *) echo "error: git grep failed" >&2; exit 1 ;;
    esac
else
    echo "skipped: $ROOT is not the top of a git checkout (or git is missing), so there is no list of tracked files"
fi

step "cargo fmt --all --check"
cargo fmt --all --check

step "cargo clippy --workspace --all-targets -- -D warnings"
cargo clippy --workspace --all-targets -- -D warnings

step "cargo test --workspace"
cargo test --workspace

# Deterministic (seeded) fuzzing of the URDF and scenario parsers, the run path and every
# kinematics/dynamics entry point: 0 panics, 0 non-finite results, 0 hangs (~20 s;
# the longer command is in docs/robustness.md).
step "lwa4-fuzz --seed 1 (urdf 2·10⁴, scenario 300, arrays 10⁵ inputs)"
cargo run --quiet -p lwa4-fuzz -- --seed 1 --urdf 20000 --scenario 300 --arrays 100000

# The `live` feature (Foxglove websocket server, tokio) is off by default; build and test it
# here so it cannot rot unseen (≈ 2 min on a cold cache).
step "cargo clippy -p lwa4-sim -p lwa4-cli --features live, test record_live"
cargo clippy -p lwa4-sim -p lwa4-cli --features live --all-targets -- -D warnings
cargo test -p lwa4-sim --features live --test record_live

VENV="$ROOT/.venv"
if [ ! -x "$VENV/bin/python" ]; then
    step "creating $VENV"
    "${PYTHON:-python3}" -m venv "$VENV"
fi
PY="$VENV/bin/python"
export PIP_DISABLE_PIP_VERSION_CHECK=1

step "pip install -r crates/lwa4-py/requirements-test.txt"
"$PY" -m pip install --quiet -r crates/lwa4-py/requirements-test.txt

step "pip install ./crates/lwa4-py (maturin, release build)"
# A `maturin develop` leaves the compiled module inside the source tree; it must not be
# packaged (or imported) instead of the one built now.
rm -f crates/lwa4-py/python/lwa4/_lwa4*.so
"$PY" -m pip install --quiet --force-reinstall --no-deps ./crates/lwa4-py

step "mypy.stubtest lwa4 (the stubs match the built module)"
MYPY_CACHE_DIR="$VENV/.mypy_cache" "$PY" -m mypy.stubtest lwa4

step "pytest crates/lwa4-py/tests"
"$PY" -m pytest crates/lwa4-py/tests

step "all tests passed"
