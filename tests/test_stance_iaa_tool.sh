#!/bin/sh
# Runs the built stance-iaa command on the bundled OpenSim IAA inputs and checks its exit codes and
# messages. Usage: test_stance_iaa_tool.sh <path to stance-iaa> <data directory> <scratch directory>
set -u
tool=$1
data=$2/running_hamner2010_subject02_iaa
out=$3
rm -rf "$out" && mkdir -p "$out"
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# expect <code> <text the output must contain> <args...>
expect() {
  code=$1; text=$2; shift 2
  "$tool" "$@" >"$out/stdout" 2>"$out/stderr"
  rc=$?
  [ "$rc" -eq "$code" ] || fail "stance-iaa $*: exit code $rc, expected $code"
  grep -qF -- "$text" "$out/stdout" "$out/stderr" || fail "stance-iaa $*: output lacks '$text'"
}

expect 0 "--moment-arms-dir" --help
expect 2 "unknown argument '--frobnicate'" --frobnicate
expect 2 "--threads" --setup "$data/double_pendulum_Setup_IAA.xml" --threads -1
expect 2 "'maybe'" --setup "$data/double_pendulum_Setup_IAA.xml" --policy maybe
expect 1 "nowhere.xml" --setup "$out/nowhere.xml"
expect 1 "subject02_running_CMC_states.sto" --setup "$data/subject02_Setup_IAA_02_232.xml" --out "$out/r0"
expect 0 "frames: 46" --setup "$data/double_pendulum_Setup_IAA.xml" --out "$out/pendulum"
expect 0 "frames: 36" --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --step-interval 1 --policy opensim --threads 2 --out "$out/run"
grep -qF "not computed: 92 muscle contributors" "$out/stdout" || fail "running set: muscle contributors not reported"
# A setup reproduces OpenSim's analysis: its activation policy unless --policy says otherwise.
expect 0 "activation policy: opensim," --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --out "$out/run_default"
expect 0 "activation policy: paper," --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --policy paper --out "$out/run_paper"
[ -f "$out/run/subject02_running_arms_InducedAccelerations_center_of_mass.sto" ] || fail "running set: no mass-centre file"
[ -f "$out/run/subject02_running_arms_InducedAccelerations_induced_constraint_reactions.sto" ] || fail "running set: no reactions file"

# Sanity checks: printed one line each; --strict passes on the real trial and fails, with exit code 1
# and the check's name, when the two plates' columns are exchanged (the swinging foot gets a CoP).
expect 0 "check gravity_in_flight: " --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --step-interval 1 --strict --out "$out/strict_ok"
grep -qF "sampling: kinematics 36 rows over [0.74, 1.02] s" "$out/stdout" || fail "running set: no sampling line"
grep -qF "FAILED" "$out/stdout" && fail "running set: a check failed"
sed -e 's/<force_identifier>ground_/<force_identifier>X_/; s/<point_identifier>ground_/<point_identifier>X_/; s/<torque_identifier>ground_/<torque_identifier>X_/' \
    -e 's/<force_identifier>1_ground_/<force_identifier>ground_/; s/<point_identifier>1_ground_/<point_identifier>ground_/; s/<torque_identifier>1_ground_/<torque_identifier>ground_/' \
    -e 's/<force_identifier>X_/<force_identifier>1_ground_/; s/<point_identifier>X_/<point_identifier>1_ground_/; s/<torque_identifier>X_/<torque_identifier>1_ground_/' \
    -e "s#<datafile>#<datafile>$(cd "$data" && pwd)/#" "$data/subject02_grf_HiFreq.xml" >"$out/swapped_grf.xml"
expect 0 "checks: FAILED" --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --loads "$out/swapped_grf.xml" --step-interval 1 --out "$out/swapped"
expect 1 "' failed: " --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --loads "$out/swapped_grf.xml" --step-interval 1 --strict \
  --out "$out/swapped_strict"
# Time ranges outside the kinematics are errors naming both ranges (PROVENANCE: states 0.74-1.02 s).
expect 1 "[0.74, 1.02] s" --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --t0 0.5 --out "$out/range"
expect 0 "--strict" --help

[ "$failures" -eq 0 ] && echo "all stance-iaa command checks passed"
[ "$failures" -eq 0 ]
