#!/usr/bin/env bash
# runout analyze and plot on local run folders holding planted summaries (a known two-slope law per size):
# the transition points come back, the figures are drawn by gnuplot and are valid SVG, bad usage exits 2.
# Usage: analyze_test.sh RUNOUT_EXE
set -euo pipefail
RUNOUT=$1
PY=/usr/bin/python3
[[ -x $PY ]] || PY=python3
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# 2 sizes x 10 alpha_eff x 3 mu_p; break at (8, 2.0) for R_i/d = 2.5 and (4, 2.8) for 5; 1 % noise.
$PY - "$TMP/runs" <<'PY'
import json, math, os, random, sys
root = sys.argv[1]
rng = random.Random(5)
k = 0
for L, ac, Rc in ((2.5, 8.0, 2.0), (5.0, 4.0, 2.8)):
    for mu_p in (0.2, 0.4, 0.6):
        for i in range(10):
            a_eff = 0.5 * 24 ** (i / 9)
            R = Rc * (a_eff / ac if a_eff <= ac else math.sqrt(a_eff / ac)) * math.exp(rng.gauss(0, 0.01))
            d = os.path.join(root, "run%03d" % k); k += 1
            os.makedirs(d)
            s = {"status": "at_rest", "R_i_over_d": L, "alpha": a_eff * math.sqrt(0.4 + 2 * mu_p), "mu_p": mu_p,
                 "mu_w": 0.4, "runout": R, "halt_time_s": 0.3, "H_inf_m": 0.01, "n_grains": 100, "R_inf_m": 0.03,
                 "runout_histogram": {"r_m": [0.001 * (j + 0.5) for j in range(30)],
                                      "P_dm": [max(0.0, 30 - j) for j in range(30)]}}
            json.dump(s, open(os.path.join(d, "summary.json"), "w"))
PY

"$RUNOUT" analyze --from "$TMP/runs" --boot 30 --json > "$TMP/a.json" || fail "analyze exited $?"
$PY - "$TMP/a.json" <<'PY' || fail "analyze --json"
import json, sys
r = json.loads(open(sys.argv[1]).read().splitlines()[0])
assert r["ok"] and len(r["runs"]) == 60, r.keys()
s = {x["R_i_over_d"]: x for x in r["sizes"]}
assert s[2.5]["ok"] and abs(s[2.5]["alpha_c"] - 8) < 0.4 and abs(s[2.5]["R_c"] - 2.0) < 0.06, s[2.5]
assert s[5.0]["ok"] and abs(s[5.0]["alpha_c"] - 4) < 0.2 and abs(s[5.0]["R_c"] - 2.8) < 0.08, s[5.0]
assert s[2.5]["bootstrap"]["ok"] and s[2.5]["bootstrap"]["alpha_c_std"] > 0
assert r["alpha_c_inf_source"] == "paper" and "nu" in r["collapse"]
PY
"$RUNOUT" analyze --from "$TMP/runs" --boot 10 > "$TMP/a.txt" || fail "analyze (text)"
grep -q "transition point per size" "$TMP/a.txt" || fail "analyze text lacks the transition table"

"$RUNOUT" plot --from "$TMP/runs" --boot 10 --per-run -o "$TMP/fig" > "$TMP/p.txt" || fail "plot exited $?"
for f in runout_vs_alpha_eff runout_vs_alpha alpha_c_vs_size R_c_vs_size pdm_run000; do
  [[ -s $TMP/fig/$f.svg && -s $TMP/fig/$f.gp && -s $TMP/fig/$f.dat ]] || fail "plot did not write $f.{svg,gp,dat}"
  $PY -c "import sys, xml.etree.ElementTree as E; r = E.parse(sys.argv[1]).getroot(); assert r.tag.endswith('svg')" \
    "$TMP/fig/$f.svg" || fail "$f.svg is not SVG"
done
grep -q "$TMP/fig/runout_vs_alpha_eff.svg" "$TMP/p.txt" || fail "plot does not print the image paths"
[[ $(ls "$TMP/fig"/pdm_*.svg | wc -l) == 60 ]] || fail "--per-run: not one P_dm figure per run"
"$RUNOUT" plot --from "$TMP/runs" --boot 10 -o "$TMP/fig2" --json > "$TMP/p2.txt" || fail "plot --json"
! ls "$TMP/fig2"/pdm_*.svg > /dev/null 2>&1 || fail "per-run figures for 60 runs without --per-run"
$PY -c "import json,sys; [json.loads(l) for l in open(sys.argv[1])]" "$TMP/p2.txt" || fail "plot --json lines"

# A real run (106 spheres, ~2 s) with the correlation asked for: its results.h5 gives the per-run energy
# budget and G(z) figures.
cat > "$TMP/s.json" <<'JSON'
{"schema": "runout.column/1", "grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 3, "alpha": 2, "seed": 1,
 "correlation_t_s": 0.05}
JSON
"$RUNOUT" run "$TMP/s.json" -o "$TMP/real/s1" -q > /dev/null || fail "run of the sphere column"
"$RUNOUT" plot --from "$TMP/real" -o "$TMP/fig3" > /dev/null || fail "plot of a real run"
for f in energy_s1 correlation_s1 pdm_s1 xi_over_H_t; do
  [[ -s $TMP/fig3/$f.svg ]] || fail "plot of a real run did not draw $f.svg"
done
grep -q "closes to" "$TMP/fig3/energy_s1.gp" || fail "energy figure without the budget closure in its title"

# Usage errors: exit 2 with a message.
set +e
"$RUNOUT" analyze > /dev/null 2> "$TMP/e1"; [[ $? == 2 ]] || fail "analyze without input: exit not 2"
grep -q "sweep id, job ids or --from" "$TMP/e1" || fail "analyze without input: message"
"$RUNOUT" analyze --from "$TMP/nothing-here" > /dev/null 2>&1; [[ $? == 2 ]] || fail "analyze --from missing: exit not 2"
"$RUNOUT" plot --from "$TMP/runs" -o "$TMP/f2" --format jpg > /dev/null 2>&1; [[ $? == 2 ]] || fail "plot --format jpg"
set -e
echo "analyze_test: ok"
