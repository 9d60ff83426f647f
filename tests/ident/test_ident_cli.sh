#!/usr/bin/env bash
# lqdg-ident end to end on SIL flights (ctest "ident_cli"; issue 14, docs/identification.md):
# a short chirp flight is identified (the config's inertias and rotor time constant come back
# within 3 % / 10 %), the patch holds exactly the identified keys and the design weights
# scaled by (I_config / I_identified)^2 (--weights scale, the default; --weights keep writes
# none), the merged config flies in lqdg-sil, the report and its plots are written; a validation flight of the same rig passes
# (exit 0), one of a rig 30 % heavier fails (exit 3). Then the refusals: usage (exit 2), a
# missing file, a directory, a CSV that is not a flight, a flight too short, a flight without
# excitation, an axis asked for that the flight does not excite (exit 1, each with its reason).
#   usage: test_ident_cli.sh <lqdg-sil> <scratch directory>
# Python: $LQDG_PYTHON, else <repo>/.venv/bin/python (tools/scripts/venv.sh makes it); exit 77
# (skipped) if it lacks the packages of tools/python/requirements.txt that lqdg-ident needs, 1
# if $LQDG_PYTHON names it (tests/support/python.sh).
set -u
SIL=${1:?lqdg-sil}
WORK=${2:?scratch directory}
REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
# shellcheck source=../support/python.sh
source "$REPO/tests/support/python.sh"
require_python "$REPO" numpy scipy matplotlib tomlkit
export PYTHONPATH="$REPO/tools/python${PYTHONPATH:+:$PYTHONPATH}"
IDENT=("$PY" -m lqdg_ident)
rm -rf "$WORK"
mkdir -p "$WORK"
status=0
fail() { echo "FAIL $*"; status=1; }
# expect CODE TEXT CMD...: the command exits CODE and its stderr contains TEXT
expect() {
  local code=$1 text=$2
  shift 2
  "$@" >"$WORK/out" 2>"$WORK/err"
  local rc=$?
  if [ $rc -ne "$code" ]; then fail "exit $rc (want $code): $*"; sed 's/^/  /' "$WORK/err" | tail -5; return; fi
  grep -qF -- "$text" "$WORK/err" || { fail "no '$text' in the error of: $*"; sed 's/^/  /' "$WORK/err" | tail -5; }
}
fly() {  # fly OUT ARGS...: one lqdg flight
  local out=$1
  shift
  "$SIL" --no-lcm --no-plots -q --controller lqdg --out "$WORK/$out" "$@" >"$WORK/$out.log" 2>&1 ||
    { echo "FAIL: lqdg-sil $*"; cat "$WORK/$out.log"; exit 1; }
}
printf '[scenario]\nname = "level"\nduration_s = 6.0\n' >"$WORK/level.toml"
printf '[scenario]\nname = "heavy"\nduration_s = 6.0\n[plant]\ninertia_scale = [1.3, 1.3, 1.3]\n' >"$WORK/heavy.toml"
CH='roll:chirp:2:0.1-1.5@0.5:11'
fly fit --scenario "$WORK/level.toml" --duration 12 --excitation "$CH" \
    --excitation 'pitch:chirp:2:0.12-1.4@0.5:11' --excitation 'yaw:chirp:2:0.15-1.3@0.5:11'
PR=(--excitation 'roll:prbs:2:0.25@0.5:5' --excitation 'pitch:prbs:2:0.25@0.5:5' --excitation 'yaw:prbs:2:0.25@0.5:5')
fly val --scenario "$WORK/level.toml" "${PR[@]}"
fly heavy --scenario "$WORK/heavy.toml" "${PR[@]}"
fly level --scenario "$WORK/level.toml"
fly pitchonly --scenario "$WORK/level.toml" --excitation 'pitch:chirp:2:0.2-1.5@0.5:5'

# --help: every flag and the exit codes
"${IDENT[@]}" --help >"$WORK/help" || fail "--help exits $?"
for s in --validate --write-config --merged-config --weights --report --json --solve --axes --flight \
         --max-ci --min-fit "exit status:" "  3  identified, but the validation"; do
  grep -qF -- "$s" "$WORK/help" || fail "--help lacks $s"
done

# the identification, its outputs, the validation passing
"${IDENT[@]}" "$WORK/fit/lqdg.csv" --validate "$WORK/val/lqdg.csv" --report "$WORK/report" \
    --write-config "$WORK/patch.toml" --merged-config "$WORK/rig.toml" --json "$WORK/r.json" \
    2>"$WORK/ident.err"
rc=$?
[ $rc -eq 0 ] || { fail "identification exits $rc"; cat "$WORK/ident.err"; }
"$PY" - "$WORK" "$REPO/config/rig.toml" <<'PY' || status=1
import json, sys, tomllib, pathlib
w = pathlib.Path(sys.argv[1])
cfg = tomllib.loads(pathlib.Path(sys.argv[2]).read_text())
r = json.loads((w / "r.json").read_text())
patch = tomllib.loads((w / "patch.toml").read_text())
bad = []
want = {"rig": {"ixx", "iyy", "izz"}, "design": {"rotor_tau_s", "game", "lqr"},
        "esc": {"full_scale_rpm"}}
if {k: set(v) for k, v in patch.items()} != want:
    bad.append(f"patch keys {patch} are not {want}")
for i, k in enumerate(("ixx", "iyy", "izz")):
    err = patch["rig"][k] / cfg["rig"][k] - 1
    if abs(err) > 0.03:
        bad.append(f"{k} {patch['rig'][k]} is {100 * err:+.2f} % off the true {cfg['rig'][k]}")
    row = r["axes"][i]
    if not 0 < row["inertia_ci"] < 0.03 * row["inertia"]:
        bad.append(f"{k}: interval {row['inertia_ci']}")
if abs(patch["design"]["rotor_tau_s"] / 0.02 - 1) > 0.10:
    bad.append(f"rotor_tau_s {patch['design']['rotor_tau_s']} is not 0.02 within 10 %")
if abs(patch["esc"]["full_scale_rpm"] / 6000 - 1) > 0.01:
    bad.append(f"full_scale_rpm {patch['esc']['full_scale_rpm']}")
v = r["validation"]
if not v["ok"] or v["min_fit"] < 80:
    bad.append(f"validation {v}")
merged = tomllib.loads((w / "rig.toml").read_text())
if merged["rig"]["ixx"] != patch["rig"]["ixx"] or merged["loop"] != cfg["loop"]:
    bad.append("the merged config is not the config with the patch")
# --weights scale (the default): r and rd x (I_config / I_identified)^2 in patch and merged
for i, ax in enumerate(("roll", "pitch", "yaw")):
    f = (cfg["rig"][("ixx", "iyy", "izz")[i]] / patch["rig"][("ixx", "iyy", "izz")[i]]) ** 2
    for kind, k in (("game", "r"), ("game", "rd"), ("lqr", "r")):
        want_w = cfg["design"][kind][ax][k] * f
        for name, doc in (("patch", patch), ("merged config", merged)):
            got = doc["design"][kind][ax][k]
            if abs(got / want_w - 1) > 1e-5:
                bad.append(f"{name}: design.{kind}.{ax}.{k} {got}, not {want_w:.6g}")
    if merged["design"]["game"][ax]["q"] != cfg["design"]["game"][ax]["q"]:
        bad.append(f"merged config: the {ax} q changed")
for f in ("identification.md", "fit.png", "validation.png"):
    p = w / "report" / f
    if not p.is_file() or (f.endswith(".png") and p.read_bytes()[:8] != b"\x89PNG\r\n\x1a\n"):
        bad.append(f"report/{f} missing or not a PNG")
md = (w / "report" / "identification.md").read_text()
for s in ("## Identified", "## Validation on a second flight", "![fit.png](fit.png)"):
    if s not in md:
        bad.append(f"report lacks {s}")
for b in bad:
    print("FAIL", b)
sys.exit(1 if bad else 0)
PY
# the merged config is a valid rig config: lqdg-sil designs its gains from it and flies
"$SIL" --config "$WORK/rig.toml" --scenario "$WORK/level.toml" --duration 1 --no-lcm --no-plots \
    -q --out "$WORK/merged-flight" >"$WORK/merged.log" 2>&1 ||
  { fail "lqdg-sil refuses the merged config"; cat "$WORK/merged.log"; }

# a rig that is not the one identified: the validation fails (exit 3, outputs still written)
expect 3 "below --min-fit 80 %" "${IDENT[@]}" "$WORK/fit/lqdg.csv" --validate "$WORK/heavy/lqdg.csv" \
    --json "$WORK/heavy.json"
[ -s "$WORK/heavy.json" ] || fail "no JSON after a failed validation"

# refusals
expect 2 "unrecognized arguments" "${IDENT[@]}" "$WORK/fit/lqdg.csv" --bogus
expect 2 "outside [0.1, 10] s" "${IDENT[@]}" "$WORK/fit/lqdg.csv" --segment-s 0
expect 2 "expected a comma list of roll, pitch, yaw" "${IDENT[@]}" "$WORK/fit/lqdg.csv" --axes tilt
expect 2 "--validate-flight needs --validate" "${IDENT[@]}" "$WORK/fit/lqdg.csv" --validate-flight 1
expect 2 "--weights applies to --write-config and --merged-config" "${IDENT[@]}" \
    "$WORK/fit/lqdg.csv" --weights keep
expect 2 "invalid choice: 'both'" "${IDENT[@]}" "$WORK/fit/lqdg.csv" --weights both
# --weights keep: the patch holds the identified keys only
"${IDENT[@]}" "$WORK/fit/lqdg.csv" --weights keep --write-config "$WORK/keep.toml" 2>"$WORK/err" ||
  fail "--weights keep exits $?"
grep -q '^\[design.game' "$WORK/keep.toml" && fail "--weights keep wrote weights: $(cat "$WORK/keep.toml")"
sed 's/^rd = 16.0 *$/rd = -16.0/' "$REPO/config/rig.toml" >"$WORK/badrd.toml"
expect 1 "design.game.pitch.rd: must be a positive number" "${IDENT[@]}" "$WORK/fit/lqdg.csv" \
    --config "$WORK/badrd.toml" --write-config "$WORK/x.toml"
expect 1 "not a regular file" "${IDENT[@]}" "$WORK/nonexistent.csv"
mkdir -p "$WORK/dir.csv"
expect 1 "not a regular file" "${IDENT[@]}" "$WORK/dir.csv"
printf 'a,b\n1,2\n' >"$WORK/other.csv"
expect 1 "missing columns t, roll_meas" "${IDENT[@]}" "$WORK/other.csv"
head -c 0 /dev/null >"$WORK/empty.csv"
expect 1 "not a CSV with a header line" "${IDENT[@]}" "$WORK/empty.csv"
head -n 400 "$WORK/fit/lqdg.csv" >"$WORK/short.csv"
expect 1 "399 samples in ARMED; identification needs at least 1000" "${IDENT[@]}" "$WORK/short.csv"
awk -F, -v OFS=, 'NR == 700 { $8 = "zz" } { print }' "$WORK/fit/lqdg.csv" >"$WORK/bad.csv"
expect 1 "column roll_meas: 'zz' is not a number" "${IDENT[@]}" "$WORK/bad.csv"
awk -F, -v OFS=, 'NR == 700 { $8 = "nan" } { print }' "$WORK/fit/lqdg.csv" >"$WORK/nan.csv"
expect 1 "angles: not a finite number at t = 1.396 s" "${IDENT[@]}" "$WORK/nan.csv"
# a row that is not ARMED is not flight data: it counts as a gap, reported
awk -F, -v OFS=, 'NR == 700 { $NF = "FAILSAFE" } { print }' "$WORK/fit/lqdg.csv" >"$WORK/gap.csv"
"${IDENT[@]}" "$WORK/gap.csv" 2>"$WORK/err" >/dev/null
grep -qF "in 2 gap-free runs (1 steps missing)" "$WORK/err" || fail "the gap is not reported"
expect 1 "no axis could be identified" "${IDENT[@]}" "$WORK/level/lqdg.csv"
grep -qF "too little excitation on this axis" "$WORK/err" || fail "no excitation reason"
expect 1 "an axis asked for with --axes could not be identified" "${IDENT[@]}" \
    "$WORK/pitchonly/lqdg.csv" --axes roll,pitch
grep -qF "roll: the 95 % interval of the inertia" "$WORK/err" || fail "no reason for roll"
# without --axes the excited axis is identified and the others are named
"${IDENT[@]}" "$WORK/pitchonly/lqdg.csv" --write-config "$WORK/pitch.toml" 2>"$WORK/err" ||
  fail "pitch-only flight exits $?"
grep -q '^iyy = ' "$WORK/pitch.toml" && ! grep -q '^ixx = ' "$WORK/pitch.toml" ||
  fail "the pitch-only patch is not iyy alone: $(cat "$WORK/pitch.toml")"
expect 1 "--flight applies to LCM logs" "${IDENT[@]}" "$WORK/fit/lqdg.csv" --flight 2
printf '[rig]\nixx = -1\n' >"$WORK/badcfg.toml"
expect 1 "rig.ixx: must be a positive number" "${IDENT[@]}" "$WORK/fit/lqdg.csv" --config "$WORK/badcfg.toml"
expect 1 "cannot write an output" "${IDENT[@]}" "$WORK/fit/lqdg.csv" --write-config "$WORK/dir.csv"
[ $status -eq 0 ] && echo "lqdg-ident CLI: all checks passed"
exit $status
