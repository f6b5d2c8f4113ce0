#!/usr/bin/env bash
# Cross-check of the Rust exact integrator against scipy (DOP853) and diffrax (JAX, Dopri8):
# builds the release binary, sets up validation/crosscheck/.venv from requirements.txt (pinned),
# runs crosscheck.py. If the diffrax stack cannot be installed, scipy alone is compared and the
# output says so. Usage: bash validation/crosscheck/run.sh [--periods N] [--omega W] [--out F]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
cd "$root"
cargo build --release --quiet
target="${CARGO_TARGET_DIR:-$root/target}"
# A private copy of the binary: a shared target dir may be rebuilt by another checkout meanwhile.
bin="$(mktemp -d)/vibroimpact"
cp "$target/release/vibroimpact" "$bin"
venv="$here/.venv"
py="$venv/bin/python"
if [ ! -x "$py" ]; then
    python3 -m venv "$venv"
fi
"$py" -m pip install --quiet --disable-pip-version-check numpy==2.4.6 scipy==1.17.1
extra=()
if ! "$py" -m pip install --quiet --disable-pip-version-check -r "$here/requirements.txt"; then
    echo "crosscheck: the diffrax/JAX stack of requirements.txt could not be installed; comparing with scipy only"
    extra+=(--no-diffrax)
fi
"$py" "$here/crosscheck.py" --bin "$bin" "${extra[@]}" "$@"
