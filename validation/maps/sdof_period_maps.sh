#!/usr/bin/env bash
# The s.d.o.f. (omega, beta) period maps of docs/figures.md with the two-parameter bifurcation
# curves overlaid: the symmetry breaking of the symmetric period-one orbit (located
# at omega 4.6215 at beta 51.0997 and followed by `curve` down to beta 6 and up to 60) and the
# grazing of the non-impacting orbit (located at omega 4.4721 at beta 19 from the linear
# response and followed by `curve` down to 6 and up to 60), passed to `map` as `task.curves`.
# Usage: validation/maps/sdof_period_maps.sh OUT_DIR   (BIN=path to the binary, default the
# release build). Writes OUT_DIR/{sb-down,sb-up,gr-down,gr-up}.json (the curves),
# OUT_DIR/map-sdof-omega-beta{,-wide}.json (the scenes) and runs them into OUT_DIR.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:?usage: sdof_period_maps.sh OUT_DIR}
mkdir -p "$out"; out=$(cd "$out" && pwd)
bin=${BIN:-$root/target/release/vibroimpact}
curve() { "$bin" curve --model sdof "$@" --json; }
# Symmetry breaking: the symmetric orbit continued from the search around 4.62.
curve --set sdof.beta=51.0997 --kind symmetry_breaking --param2 sdof.beta --from2 51.0997 --to2 35 --start 4.62 --steps 40 > "$out/sb-down.json"
curve --set sdof.beta=51.0997 --kind symmetry_breaking --param2 sdof.beta --from2 51.0997 --to2 60 --start 4.62 --steps 20 > "$out/sb-up.json"
# Grazing: from the linear response at omega 4.5, beta 19 (x = beta (1 - w^2) / D, v = beta 2
# zeta w^2 / D, D = (1 - w^2)^2 + (2 zeta w)^2 at tau = 0, gap 1, zeta 0.005); from rest the
# free transient impacts and the search finds no grazing.
echo '{"tau": 0, "x": [-0.98699], "v": [0.010383]}' > "$out/linear-4.5.json"
curve --set sdof.beta=19 --kind grazing --param2 sdof.beta --from2 19 --to2 6 --start 4.5 --search 0.1 --steps 26 --initial "$out/linear-4.5.json" > "$out/gr-down.json"
curve --set sdof.beta=19 --kind grazing --param2 sdof.beta --from2 19 --to2 60 --start 4.5 --search 0.1 --steps 82 --initial "$out/linear-4.5.json" > "$out/gr-up.json"
python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
def pts(*names):
    p = []
    for n in names:
        q = [[x["param"], x["param2"]] for x in json.load(open(f"{out}/{n}.json"))["points"]]
        p = (q[::-1] + p[1:]) if not p else (p + q[1:])
    return sorted(p, key=lambda z: z[1])
curves = [{"label": "symmetry breaking (curve)", "points": pts("sb-down", "sb-up")},
          {"label": "grazing (curve)", "points": pts("gr-down", "gr-up")}]
for name, b0, b1, n1, n2 in [("map-sdof-omega-beta", 35, 60, 76, 51), ("map-sdof-omega-beta-wide", 6, 60, 46, 28)]:
    task = {"kind": "map", "param": "omega", "from": 3.5, "to": 5, "steps": n1, "param2": "sdof.beta",
            "from2": b0, "to2": b1, "steps2": n2, "transient": 5000, "follow": True, "curves": curves,
            "out": f"{name}.json", "svg": f"{name}.svg"}
    json.dump({"description": f"s.d.o.f. period map, paper zeta and w^2, with the symmetry-breaking and grazing curves of `curve` (validation/maps/sdof_period_maps.sh)",
               "model": {"model": "sdof"}, "task": task}, open(f"{out}/{name}-scene.json", "w"), indent=1)
PY
for name in map-sdof-omega-beta map-sdof-omega-beta-wide; do
  "$bin" run "$out/$name-scene.json" --quiet | tee "$out/$name.txt"
done
