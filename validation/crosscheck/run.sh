#!/usr/bin/env bash
# Cross-check of the Rust exact integrator against scipy (DOP853) and diffrax (JAX, Dopri8):
# builds the release binary, sets up validation/crosscheck/.venv from requirements.txt (pinned),
# runs crosscheck.py. If the diffrax stack cannot be installed, scipy alone is compared and the
# output says so. Usage: bash validation/crosscheck/run.sh [--periods N] [--omega W] [--out F]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
cd "$root"
# The binary cargo reports (wherever the target dir is), copied: a shared target dir may be
# rebuilt by another checkout meanwhile.
exe="$(cargo build --release --quiet --bin vibroimpact --message-format=json \
    | python3 -c 'import json,sys
for l in sys.stdin:
    m = json.loads(l)
    if m.get("reason") == "compiler-artifact" and m.get("executable"): print(m["executable"])' | tail -n 1)"
bin="$(mktemp -d)/vibroimpact"
cp "$exe" "$bin"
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
# the two-span beam (8 elements, sites at nodes 4 and 8) with a one-sided preloaded
# face at node 8 and a damped face at node 4, through `export --json` and `simulate --json`
# of several sites.
echo
"$py" "$here/crosscheck.py" --bin "$bin" --no-diffrax "$@" --periods 8 \
    --set beam.elements=8 --set contact.node=4 --set contacts.0.dashpot_neg=2 \
    --set contacts.1.node=8 --set contacts.1.gap_pos=-0.1 --set contacts.1.gap_neg=none
