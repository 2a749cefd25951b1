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

# A replicate sweep's directory (as `runout sweep --seeds 3` would give, fetched): 2 sizes x 10 alpha_eff x
# 3 seeds, each run a folder with config.json (the seed differs) and summary.json (R with 5 % noise of its own).
$PY - "$TMP/reps" <<'PY'
import json, math, os, random, sys
root = sys.argv[1]
rng = random.Random(9)
k = 0
for L, ac, Rc in ((2.5, 8.0, 2.0), (5.0, 4.0, 2.8)):
    for i in range(10):
        a_eff = ac / 6 * 24 ** (i / 9)  # spanning each size's alpha_c, as a study chooses them
        alpha = a_eff * math.sqrt(0.4 + 2 * 0.4)
        for seed in (1, 2, 3):
            R = Rc * (a_eff / ac if a_eff <= ac else math.sqrt(a_eff / ac)) * (1 + rng.gauss(0, 0.05))
            d = os.path.join(root, "j-%08d" % k); k += 1
            os.makedirs(d)
            c = {"schema": "runout.column/1", "grain_model": "sphere", "d_m": 0.002, "R_i_m": 0.002 * L,
                 "H_i_m": 0.002 * L * alpha, "mu_p": 0.4, "mu_w": 0.4, "seed": seed}
            s = {"status": "at_rest", "R_i_over_d": L, "alpha": alpha, "mu_p": 0.4, "mu_w": 0.4, "runout": R,
                 "seed": seed, "halt_time_s": 0.3, "H_inf_m": 0.01, "n_grains": 100, "R_inf_m": 0.03}
            json.dump(c, open(os.path.join(d, "config.json"), "w"))
            json.dump(s, open(os.path.join(d, "summary.json"), "w"))
PY
"$RUNOUT" analyze --from "$TMP/reps" --boot 0 --bootstrap 200 --json > "$TMP/r.json" || fail "analyze of replicates exited $?"
$PY - "$TMP/r.json" <<'PY' || fail "analyze --json of a replicate sweep"
import json, sys
r = json.loads(open(sys.argv[1]).read().splitlines()[0])
assert len(r["runs"]) == 60 and len(r["points"]) == 20, (len(r["runs"]), len(r["points"]))
for p in r["points"]:
    assert p["n"] == 3 and p["error_bar"] and p["R_se"] > 0 and sorted(p["seeds"]) == [1, 2, 3], p
    assert p["key_source"] == "config" and '"seed"' not in p["key"], p
rb = r["replicate_bootstrap"]
assert rb["ok"] and rb["n_boot"] == 200 and rb["replicated_points"] == 20, rb
assert r["weighting"] == "pooled", r["weighting"]
planted = {2.5: (8.0, 2.0), 5.0: (4.0, 2.8)}
for s in r["sizes"]:
    ac, Rc = planted[s["R_i_over_d"]]
    b = s["replicate_bootstrap"]
    assert s["ok"] and s["weighted"] and s["weights"] == "n/s_pooled^2", s
    assert b["alpha_c"]["n_ok"] == 200 and 0 < b["alpha_c"]["std"] < 0.2 * ac, b
    assert abs(s["alpha_c"] - ac) < 4 * b["alpha_c"]["std"], (s["alpha_c"], b)
    assert abs(s["R_c"] - Rc) < 4 * b["R_c"]["std"], (s["R_c"], b)
    assert abs(s["slope_below"] - 1) < 4 * b["slope_below"]["std"], s
c = r["collapse"]
assert c["ok"] and c["n"] == 20 and c["replicate_bootstrap"]["nu"]["std"] > 0, c
PY
"$RUNOUT" analyze --from "$TMP/reps" --boot 0 --bootstrap 50 > "$TMP/r.txt" || fail "analyze of replicates (text)"
grep -q "points (20: runs grouped by configuration" "$TMP/r.txt" || fail "analyze text lacks the points table"
grep -q "bootstrap over replicates (50 resamples" "$TMP/r.txt" || fail "analyze text lacks the replicate bootstrap"
grep -Eq "^ +2.5 +0.4 +[0-9.]+ +3 +[0-9.]+ \+- [0-9.]+" "$TMP/r.txt" || fail "analyze text: no point mean +- error"
"$RUNOUT" plot --from "$TMP/reps" --boot 0 --bootstrap 20 -o "$TMP/rfig" > /dev/null || fail "plot of replicates"
grep -q "with yerrorbars" "$TMP/rfig/runout_vs_alpha_eff.gp" || fail "plot draws no error bars on R"
grep -q "bootstrap over replicates" "$TMP/rfig/alpha_c_vs_size.gp" || fail "alpha_c plot not with replicate errors"
$PY -c "import sys, xml.etree.ElementTree as E; E.parse(sys.argv[1])" "$TMP/rfig/runout_vs_alpha_eff.svg" \
  || fail "runout_vs_alpha_eff.svg is not SVG"
# One run per point (the first planted set): no error bars, and the report says why.
grep -q "60 of 60 points have one replicate: no error bar" "$TMP/a.txt" || fail "single runs: no 'no error bar' note"
! grep -q "yerrorbars" "$TMP/fig/runout_vs_alpha_eff.gp" || fail "error bars drawn for single runs"

# Usage errors: exit 2 with a message.
set +e
"$RUNOUT" analyze > /dev/null 2> "$TMP/e1"; [[ $? == 2 ]] || fail "analyze without input: exit not 2"
grep -q "sweep id, job ids or --from" "$TMP/e1" || fail "analyze without input: message"
"$RUNOUT" analyze --from "$TMP/nothing-here" > /dev/null 2>&1; [[ $? == 2 ]] || fail "analyze --from missing: exit not 2"
"$RUNOUT" plot --from "$TMP/runs" -o "$TMP/f2" --format jpg > /dev/null 2>&1; [[ $? == 2 ]] || fail "plot --format jpg"
set -e
echo "analyze_test: ok"
