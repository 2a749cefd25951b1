#!/usr/bin/env bash
# End-to-end test of the `runout` CLI (registered as ctest `cli_run` by tests/client/tests.cmake):
#   - bad configs exit 5 (invalid config) with a message on stderr that names the JSON path and, for range
#     errors, the allowed range; with --json the same error comes as one JSON object on stdout;
#   - an unreadable config file exits 2;
#   - `runout --version` prints the version;
#   - the same config twice gives the same summary (timing aside) and identical grains.csv;
#   - a tiny sphere column runs, exits 0 with status at_rest or time_limit, and writes summary.json (with
#     every documented field), config.json and grains.csv;
#   - both examples/ configs are accepted and run (a copy with t_max_s = 0.005 s, so CI stays fast).
# Usage: cli_test.sh RUNOUT_BINARY SOURCE_DIR
# JSON is checked with Debian's /usr/bin/python3 (not whatever python3 is first on PATH).
set -euo pipefail

runout="${1:?usage: cli_test.sh RUNOUT_BINARY SOURCE_DIR}"
src="${2:?usage: cli_test.sh RUNOUT_BINARY SOURCE_DIR}"
py=/usr/bin/python3
[[ -x "${runout}" ]] || { echo "cli_test: ${runout} is not an executable" >&2; exit 1; }
[[ -x "${py}" ]] || { echo "cli_test: ${py} is missing (Debian package python3)" >&2; exit 1; }

work="$(mktemp -d)"
trap 'rm -rf "${work}"' EXIT
failures=0
checks=0

fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

# A tiny valid sphere column; bad configs below are this one with one thing broken.
valid='{"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 2.5, "alpha": 1, "t_max_s": 0.02}'

# Writes a variant of $valid: mutate NAME PYTHON_EXPR, where the expression edits dict `c`.
mutate() {
  local name="$1" expr="$2"
  "${py}" - "${work}/${name}.json" "${valid}" "${expr}" <<'EOF'
import json, sys
c = json.loads(sys.argv[2])
exec(sys.argv[3])
with open(sys.argv[1], "w") as f:
    json.dump(c, f)
EOF
}

# expect_reject NAME RC JSON_PATH [NEEDLE...]: `runout run` on $work/NAME.json exits RC, its stderr
# contains JSON_PATH and every NEEDLE (fixed strings), and with --json stdout is one JSON object
# {"ok": false, "error": {"code", "path" == JSON_PATH, "message"}}.
expect_reject() {
  local name="$1" want_rc="$2" want_path="$3"
  shift 3
  local cfg="${work}/${name}.json" rc=0
  checks=$((checks + 1))
  "${runout}" run "${cfg}" -o "${work}/out-${name}" -q >"${work}/${name}.stdout" 2>"${work}/${name}.stderr" || rc=$?
  if [[ "${rc}" != "${want_rc}" ]]; then
    fail "${name}: exit ${rc}, expected ${want_rc}; stderr: $(cat "${work}/${name}.stderr")"
    return
  fi
  local err
  err="$(cat "${work}/${name}.stderr")"
  if [[ -z "${err}" ]]; then
    fail "${name}: nothing on stderr"
    return
  fi
  if [[ -n "${want_path}" && "${err}" != *"${want_path}"* ]]; then
    fail "${name}: stderr does not name the JSON path '${want_path}': ${err}"
  fi
  local needle
  for needle in "$@"; do
    if [[ "${err}" != *"${needle}"* ]]; then fail "${name}: stderr lacks '${needle}': ${err}"; fi
  done
  [[ "${want_rc}" == 5 ]] || return 0
  rc=0
  "${runout}" run "${cfg}" -o "${work}/out-${name}" -q --json >"${work}/${name}.json-stdout" 2>/dev/null || rc=$?
  if [[ "${rc}" != "${want_rc}" ]]; then
    fail "${name} --json: exit ${rc}, expected ${want_rc}"
    return
  fi
  if ! "${py}" - "${work}/${name}.json-stdout" "${want_path}" <<'EOF'
import json, sys
with open(sys.argv[1]) as f:
    text = f.read()
try:
    o = json.loads(text)
except ValueError as e:
    sys.exit("not one JSON object on stdout (%s): %r" % (e, text))
assert o.get("ok") is False, "ok is not false: %r" % o
e = o.get("error")
assert isinstance(e, dict), "no error object: %r" % o
for k in ("code", "path", "message"):
    assert isinstance(e.get(k), str), "error.%s missing or not a string: %r" % (k, e)
assert e["code"] and e["message"], "empty code or message: %r" % e
assert e["path"] == sys.argv[2], "error.path %r, expected %r" % (e["path"], sys.argv[2])
EOF
  then
    fail "${name} --json: no valid JSON error object (see above)"
  fi
}

# --- bad configs ----------------------------------------------------------------------------------
mutate neg_d 'c["d_m"] = -0.002'
expect_reject neg_d 5 /d_m "out of range" "allowed (1e-06, 1]"
mutate zero_R 'del c["R_i_over_d"]; c["R_i_m"] = 0'
expect_reject zero_R 5 /R_i_m "out of range" "allowed (0, 100]"
mutate neg_mu 'c["mu_p"] = -0.1'
expect_reject neg_mu 5 /mu_p "out of range" "allowed [0, 2]"
mutate e_zero 'c["restitution"] = 0'
expect_reject e_zero 5 /restitution "out of range" "allowed (0, 1]"
mutate e_big 'c["restitution"] = 1.5'
expect_reject e_big 5 /restitution "out of range" "allowed (0, 1]"
mutate unknown 'c["mu_pp"] = 0.4'
expect_reject unknown 5 /mu_pp "unknown field" "mu_p"
mutate missing 'del c["d_m"]'
expect_reject missing 5 /d_m "missing"
mutate string_mu 'c["mu_p"] = "0.4"'
expect_reject string_mu 5 /mu_p "expected a number"
mutate too_many 'c["max_grains"] = 10'
expect_reject too_many 5 /max_grains "max_grains = 10"
printf '{"grain_model": "sphere", "d_m": 0.002,' >"${work}/malformed.json"
expect_reject malformed 5 "" "invalid JSON"
checks=$((checks + 1))
rc=0
"${runout}" run "${work}/does-not-exist.json" -o "${work}/out-none" -q >/dev/null 2>"${work}/none.stderr" || rc=$?
if [[ "${rc}" != 2 ]]; then fail "non-existent file: exit ${rc}, expected 2"; fi
if ! grep -qF "does-not-exist.json" "${work}/none.stderr"; then
  fail "non-existent file: stderr does not name the file: $(cat "${work}/none.stderr")"
fi
if [[ -e "${work}/out-none" || -e "${work}/out-neg_d" ]]; then fail "a rejected run created its output folder"; fi

# --- --version --------------------------------------------------------------------------------------
checks=$((checks + 1))
rc=0
version="$("${runout}" --version 2>&1)" || rc=$?
if [[ "${rc}" != 0 || ! "${version}" =~ [0-9]+\.[0-9]+\.[0-9]+ ]]; then
  fail "runout --version: exit ${rc}, output '${version}'"
fi

# --- a tiny valid column ------------------------------------------------------------------------------
# check_summary DIR [STDOUT_JSON]: summary.json has every documented field and a sane status; the other
# outputs exist; with STDOUT_JSON, --json printed the same summary.
check_summary() {
  "${py}" - "$@" <<'EOF'
import json, math, os, sys
out = sys.argv[1]
with open(os.path.join(out, "summary.json")) as f:
    s = json.load(f)
fields = ["n_grains", "grain_model", "R_i_m", "H_i_m", "d_m", "alpha", "alpha_eff", "R_inf_m", "runout",
          "halt_time_s", "steps", "dt_s", "wall_s", "particle_steps_per_s", "seed", "version", "status",
          "message", "H_inf_m", "build", "contacts", "timing"]
missing = [k for k in fields if k not in s]
assert not missing, "summary.json lacks %s" % missing
assert s["status"] in ("at_rest", "time_limit"), "status %r (message %r)" % (s["status"], s["message"])
assert isinstance(s["n_grains"], int) and s["n_grains"] > 0, s["n_grains"]
assert isinstance(s["steps"], int) and s["steps"] > 0, s["steps"]
for k in ("R_i_m", "H_i_m", "d_m", "alpha", "alpha_eff", "R_inf_m", "runout", "halt_time_s", "dt_s", "wall_s",
          "particle_steps_per_s", "H_inf_m"):
    assert isinstance(s[k], (int, float)) and math.isfinite(s[k]), "%s = %r" % (k, s[k])
for k in ("build", "contacts", "timing"):
    assert isinstance(s[k], dict), "%s is not an object" % k
for f in ("config.json", "grains.csv"):
    assert os.path.getsize(os.path.join(out, f)) > 0, f + " missing or empty"
with open(os.path.join(out, "grains.csv")) as f:
    rows = [l for l in f if not l.startswith("#")]
assert len(rows) == s["n_grains"], "grains.csv has %d rows for %d grains" % (len(rows), s["n_grains"])
with open(os.path.join(out, "config.json")) as f:
    json.load(f)
if len(sys.argv) > 2:
    with open(sys.argv[2]) as f:
        printed = json.loads(f.read())
    drop = lambda d: {k: v for k, v in d.items() if k not in ("timing", "wall_s", "particle_steps_per_s")}
    assert drop(printed) == drop(s), "--json output differs from summary.json"
print("%s: %s, %d grains, %d steps, R_inf = %.4g m" % (out, s["status"], s["n_grains"], s["steps"], s["R_inf_m"]))
EOF
}

checks=$((checks + 1))
printf '%s\n' "${valid}" >"${work}/tiny.json"
rc=0
"${runout}" run "${work}/tiny.json" -o "${work}/out-tiny" -q --json >"${work}/tiny.stdout" 2>"${work}/tiny.stderr" || rc=$?
if [[ "${rc}" != 0 ]]; then
  fail "tiny sphere column: exit ${rc}; stderr: $(cat "${work}/tiny.stderr")"
elif ! check_summary "${work}/out-tiny" "${work}/tiny.stdout"; then
  fail "tiny sphere column: bad outputs (see above)"
fi

# --- the examples ----------------------------------------------------------------------------------
for ex in column-sphere column-voronoi; do
  checks=$((checks + 1))
  "${py}" - "${src}/examples/${ex}.json" "${work}/${ex}.json" <<'EOF'
import json, sys
with open(sys.argv[1]) as f:
    c = json.load(f)
c["t_max_s"] = 0.005
# The sphere example pours its ~900 grains first (about a minute, docs/engine.md 10.1, tested in
# test_engine): here the lattice build, which checks the same CLI path in a second.
if c["grain_model"] == "sphere":
    c["sphere_build"] = "lattice"
with open(sys.argv[2], "w") as f:
    json.dump(c, f)
EOF
  rc=0
  "${runout}" run "${work}/${ex}.json" -o "${work}/out-${ex}" -q >"${work}/${ex}.stdout" 2>"${work}/${ex}.stderr" || rc=$?
  if [[ "${rc}" != 0 ]]; then
    fail "examples/${ex}.json (t_max_s 0.005): exit ${rc}; stderr: $(cat "${work}/${ex}.stderr")"
  elif ! check_summary "${work}/out-${ex}"; then
    fail "examples/${ex}.json: bad outputs (see above)"
  fi
done

# --- determinism: the same config and seed twice give the same summary (timing fields aside) and
# bitwise-identical final grain states --------------------------------------------------------------
checks=$((checks + 1))
rc=0
"${runout}" run "${work}/column-voronoi.json" -o "${work}/out-column-voronoi-2" -q >/dev/null 2>&1 || rc=$?
if [[ "${rc}" != 0 ]]; then
  fail "determinism rerun: exit ${rc}"
elif ! cmp -s "${work}/out-column-voronoi/grains.csv" "${work}/out-column-voronoi-2/grains.csv"; then
  fail "determinism: grains.csv differs between two runs of one config"
elif ! "${py}" - "${work}/out-column-voronoi/summary.json" "${work}/out-column-voronoi-2/summary.json" <<'EOF'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for s in (a, b):
    for k in ("timing", "wall_s", "particle_steps_per_s"):
        s.pop(k, None)
sys.exit(0 if a == b else 1)
EOF
then
  fail "determinism: summary.json differs (beyond timing) between two runs of one config"
fi

# --preset: the preset's knobs land in the canonical config unless the file gives them.
checks=$((checks + 1))
printf '%s\n' '{"grain_model": "sphere", "d_m": 0.002, "R_i_over_d": 2.5, "alpha": 1, "t_max_s": 0.02, "stop_hold_s": 0.03}' \
  >"${work}/preset.json"
if ! "${runout}" run "${work}/preset.json" --preset draft -o "${work}/out-preset" -q >/dev/null 2>&1; then
  fail "--preset draft: the run failed"
elif ! "${py}" - "${work}/out-preset/config.json" <<'EOF'
import json, sys
c = json.load(open(sys.argv[1]))
assert c["preset"] == "draft" and c["dt_safety"] == 0.1 and c["stop_ke_fraction"] == 1e-4, c
assert c["stop_hold_s"] == 0.03, "an explicit field must override the preset"
EOF
then
  fail "--preset draft: config.json lacks the preset's values"
fi
checks=$((checks + 1))
rc=0
"${runout}" run "${work}/preset.json" --preset fastest -o "${work}/out-preset2" -q >/dev/null 2>&1 || rc=$?
[[ "${rc}" == 2 ]] || fail "--preset fastest: exit ${rc}, expected 2"

if ((failures)); then
  echo "cli_test: ${failures} failure(s) in ${checks} checks" >&2
  exit 1
fi
echo "cli_test: all ${checks} checks passed"
