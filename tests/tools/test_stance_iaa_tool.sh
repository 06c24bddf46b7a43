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
# The output parsers (superposition_within, max_total_difference, number_at_most, number_above),
# checked on made-up output before they are used.
. "$(dirname "$0")/tool_output_checks.sh"
tool_output_checks_self_test "$out/self_test"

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
grep -qF "note: 92 muscle contributors computed natively" "$out/stdout" || fail "running set: the muscles are not computed from the CMC states"
grep -qF "not computed" "$out/stdout" && fail "running set: a contributor is not computed"
# The model's 8 locked coordinates are rows of every contributor unless freed; the summary says which.
grep -qF "note: 8 locked coordinates held at q̈ = 0 in every contributor: subtalar_angle_r, mtp_angle_r" "$out/stdout" ||
  fail "running set: the held locks are not listed"
grep -qF "warning: coordinate '" "$out/stdout" && fail "running set: a locked coordinate reported as moved by CMC states"
expect 0 "note: 8 locked coordinates move freely (--free-locked-coordinates): subtalar_angle_r" \
  --setup "$data/subject02_Setup_IAA_02_232.xml" --states "$data/subject02_running_CMC_states_at_IAA_times.sto" \
  --step-interval 1 --policy opensim --free-locked-coordinates --out "$out/run_free"
cmp -s "$out/run/subject02_running_arms_InducedAccelerations_center_of_mass.sto" \
  "$out/run_free/subject02_running_arms_InducedAccelerations_center_of_mass.sto" &&
  fail "running set: freeing the locks changed no mass-centre contribution"
# States that move a locked coordinate (subtalar_angle_r + 0.2 rad in every row): warned, with the size.
awk -F '\t' 'BEGIN { OFS = "\t" } labels { for (i = 1; i <= NF; ++i) if ($i == "subtalar_angle_r") c = i; labels = 0; print; next }
  /^endheader/ { labels = 1; print; next } c { $c = $c + 0.2 } { print }' \
  "$data/subject02_running_CMC_states_at_IAA_times.sto" >"$out/moved_lock_states.sto"
expect 0 "warning: coordinate 'subtalar_angle_r' is locked at 0 rad, but the kinematics put it up to 0.2 rad away" \
  --setup "$data/subject02_Setup_IAA_02_232.xml" --states "$out/moved_lock_states.sto" --out "$out/moved_lock"
# A setup reproduces OpenSim's analysis: its activation policy unless --policy says otherwise.
expect 0 "activation policy: opensim," --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --out "$out/run_default"
expect 0 "activation policy: paper," --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --policy paper --out "$out/run_paper"
grep -qF "angular contact rows: frozen-axis rows (paper)" "$out/stdout" || fail "--policy paper: not the frozen-axis rows"
# The policy's name sets the angular rows, whatever the activation: --all-rows-on keeps OpenSim's.
expect 0 "angular contact rows: Simbody's Weld orientation equations (opensim)" --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --contact weld --policy opensim --all-rows-on --out "$out/run_weld"
grep -qF "activation policy: all rows on," "$out/stdout" || fail "--policy opensim --all-rows-on: not all rows on"
[ -f "$out/run/subject02_running_arms_InducedAccelerations_center_of_mass.sto" ] || fail "running set: no mass-centre file"
[ -f "$out/run/subject02_running_arms_InducedAccelerations_induced_constraint_reactions.sto" ] || fail "running set: no reactions file"

# A setup writes OpenSim's format: the reactions with OpenSim's columns (per constraint, the ground side
# then the rolling foot's), equal and opposite forces, output_precision's 8 decimals in every file,
# and stance's wrench at the CoP beside them, whose force is the ground side's.
run=$out/run/subject02_running_arms_InducedAccelerations
reactions=${run}_induced_constraint_reactions.sto
at_cop=$out/run/subject02_running_arms_stance_contact_wrench_at_cop.sto
grep -q "^time	total_right_foot_contact_ground_Fx	.*	total_left_foot_contact_ground_Fy	.*	total_left_foot_contact_calcn_l_Fy	" "$reactions" ||
  fail "running set: the reactions lack OpenSim's <c>_<constraint>_<frame>_F columns"
[ -f "$at_cop" ] || fail "running set: no stance wrench-at-CoP file beside OpenSim's reactions"
decimals_are "$reactions" 8 || fail "running set: the reactions are not written with output_precision's 8 decimals"
decimals_are "${run}_center_of_mass.sto" 8 || fail "running set: the mass-centre file is not written with 8 decimals"
d=$(max_combination "$reactions" total_left_foot_contact_ground_Fy "$reactions" total_left_foot_contact_calcn_l_Fy 1)
number_at_most "$d" 0 || fail "running set: ground and foot sides are not equal and opposite (|sum| up to $d)"
d=$(max_combination "$reactions" total_left_foot_contact_ground_Fy "$at_cop" total_left_foot_contact_Fy -1)
number_at_most "$d" 0 || fail "running set: the ground side's force is not the reaction on the foot (differs by $d)"
d=$(max_combination "$reactions" total_left_foot_contact_ground_Mx "$at_cop" total_left_foot_contact_Mx -1)
number_above "$d" 1 || fail "running set: the ground side's moment is the moment at the CoP (differs by only $d)"
# --format stance: the wrench on the foot at the CoP in the reactions file, numbers that read back
# exactly, no second file; --output-precision: that many decimals.
expect 0 "output format: stance" --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --format stance --out "$out/run_stance"
grep -q "^time	total_right_foot_contact_Fx	" "$out/run_stance/subject02_running_arms_InducedAccelerations_induced_constraint_reactions.sto" ||
  fail "--format stance: the reactions are not stance's <c>_<contact>_F columns"
[ -f "$out/run_stance/subject02_running_arms_stance_contact_wrench_at_cop.sto" ] && fail "--format stance: a second reactions file"
decimals_are "$out/run_stance/subject02_running_arms_InducedAccelerations_center_of_mass.sto" 8 &&
  fail "--format stance: numbers at 8 fixed decimals"
expect 0 "output format: opensim (4 decimal places)" --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --output-precision 4 --out "$out/run_p4"
decimals_are "$out/run_p4/subject02_running_arms_InducedAccelerations_center_of_mass.sto" 4 ||
  fail "--output-precision 4: not 4 decimals"
states=$data/subject02_running_CMC_states_at_IAA_times.sto
expect 2 "--output-precision applies to --format opensim" --setup "$data/subject02_Setup_IAA_02_232.xml" --states "$states" \
  --format stance --output-precision 4
expect 2 "'sto'" --setup "$data/subject02_Setup_IAA_02_232.xml" --states "$states" --format sto
expect 2 "from 0 to 30" --setup "$data/subject02_Setup_IAA_02_232.xml" --states "$states" --output-precision 31
# Translations in degrees only behind the named option, as OpenSim's in_degrees does.
expect 0 "frames: 2" --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --report-coordinates pelvis_ty --out "$out/run_ty"
grep -q "^inDegrees=no" "$out/run_ty/subject02_running_arms_InducedAccelerations_pelvis_ty.sto" || fail "pelvis_ty: converted to degrees by default"
expect 0 "times 180/pi with in_degrees" --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --report-coordinates pelvis_ty --opensim-degrees-for-translations \
  --out "$out/run_ty_deg"
grep -q "^inDegrees=yes" "$out/run_ty_deg/subject02_running_arms_InducedAccelerations_pelvis_ty.sto" ||
  fail "--opensim-degrees-for-translations: pelvis_ty not in degrees"

# A positions-only table given as states: refused, pointing at --coordinates (its bare labels would
# otherwise be read as speeds).
expect 1 "a states table needs the speeds" --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_arms_ik.mot" --out "$out/q_as_states"
grep -qF -- "--coordinates" "$out/stderr" || fail "q-only states: the message does not point at --coordinates"

# Sanity checks: printed one line each; the identities pass on the real trial, and the CoP check
# fails, with --strict an error with exit code 1 and the check's name, when the two plates' columns
# are exchanged (the swinging foot gets a CoP).
expect 0 "check gravity_in_flight: " --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --step-interval 1 --out "$out/checks_ok"
grep -qF "sampling: kinematics 36 rows over [0.74, 1.02] s" "$out/stdout" || fail "running set: no sampling line"
# The running model's 92 muscles come from the CMC states, so 'total' holds every force: the physical
# check and the reaction check pass (2.65 m/s^2 and 0.27 BW RMS), as every other check does (without
# the muscle states they fail: tests/trial/test_trial_checks.cpp).
grep -qF "check com_vs_measured: 2.65 m/s^2, tolerance 6.5 m/s^2, ok" "$out/stdout" ||
  fail "running set: the physical check does not pass on the complete total"
grep -qF "check reaction_vs_measured(left_foot_contact): 0.27 BW, tolerance 0.7 BW, ok" "$out/stdout" ||
  fail "running set: the reaction check does not pass on the complete total"
grep -qF "FAILED" "$out/stdout" && fail "running set: a check failed"
grep -q "^time	total_X	total_Y	total_Z	measured_X	measured_Y	measured_Z	glut_med1_r_X	" \
  "$out/checks_ok/subject02_running_arms_InducedAccelerations_center_of_mass.sto" ||
  fail "running set: no measured column beside total in the mass-centre file"
grep -q "	total_left_foot_contact_Mz	measured_right_foot_contact_Fx	" "$out/checks_ok/subject02_running_arms_stance_contact_wrench_at_cop.sto" ||
  fail "running set: no measured columns beside total in the wrench at the CoP"
# Every force is in 'total', so nothing is said to be missing and --strict passes (the running set
# without its muscle states fails --strict: tests/trial/test_trial_checks.cpp). The pendulum has all its
# forces too.
grep -qF "lacks the forces" "$out/stdout" && fail "running set: 'total' said to lack forces"
expect 0 "92 muscle contributors computed natively" --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --step-interval 1 --strict --out "$out/strict_muscles"
[ -f "$out/strict_muscles/subject02_running_arms_InducedAccelerations_center_of_mass.sto" ] ||
  fail "--strict with the muscles: no files written"
expect 0 "frames: 46" --setup "$data/double_pendulum_Setup_IAA.xml" --strict --out "$out/pendulum_strict"
grep -qF "lacks the forces" "$out/stdout" && fail "pendulum: 'total' said to lack forces"
sed -e 's/<force_identifier>ground_/<force_identifier>X_/; s/<point_identifier>ground_/<point_identifier>X_/; s/<torque_identifier>ground_/<torque_identifier>X_/' \
    -e 's/<force_identifier>1_ground_/<force_identifier>ground_/; s/<point_identifier>1_ground_/<point_identifier>ground_/; s/<torque_identifier>1_ground_/<torque_identifier>ground_/' \
    -e 's/<force_identifier>X_/<force_identifier>1_ground_/; s/<point_identifier>X_/<point_identifier>1_ground_/; s/<torque_identifier>X_/<torque_identifier>1_ground_/' \
    -e "s#<datafile>#<datafile>$(cd "$data" && pwd)/#" "$data/subject02_grf_HiFreq.xml" >"$out/swapped_grf.xml"
expect 0 "checks: FAILED" --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --loads "$out/swapped_grf.xml" --step-interval 1 --out "$out/swapped"
expect 1 "' failed: " --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --loads "$out/swapped_grf.xml" --step-interval 1 --strict \
  --out "$out/swapped_strict"
# The ExternalForces in the other order than the constraints that replace them (OpenSim pairs by
# order): a warning in the summary and the files' headers, an error naming the setup with --strict.
sed -e 's#<applied_to_body>calcn_r<#<applied_to_body>X<#; s#<applied_to_body>calcn_l<#<applied_to_body>calcn_r<#; s#<applied_to_body>X<#<applied_to_body>calcn_l<#' \
    -e "s#<datafile>#<datafile>$(cd "$data" && pwd)/#" "$data/subject02_grf_HiFreq.xml" >"$out/reordered_grf.xml"
expect 0 "warning: constraint 'right_foot_contact' is on calcn_r while its paired ExternalForce 'ExternalForce_1' is applied to calcn_l" \
  --setup "$data/subject02_Setup_IAA_02_232.xml" --states "$data/subject02_running_CMC_states_at_IAA_times.sto" \
  --loads "$out/reordered_grf.xml" --out "$out/reordered"
grep -qF "warning: constraint 'right_foot_contact'" "$out/reordered/subject02_running_arms_InducedAccelerations_center_of_mass.sto" ||
  fail "reordered forces: the warning is not in the output headers"
expect 1 "subject02_Setup_IAA_02_232.xml:" --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --loads "$out/reordered_grf.xml" --strict --out "$out/reordered_strict"
grep -qF "paired ExternalForce" "$out/stderr" || fail "reordered forces with --strict: the error does not say why"

# A setup with <coordinates_file> and <speeds_file> (OpenSim's AnalyzeTool: u from the speeds table, as
# it is). The CMC states table serves as both: its bare labels are q, its _u labels u, so the run must
# equal the --states run; without the <speeds_file>, u comes from splines of q and differs. Every row
# is on while loaded (--all-rows-on): the coordinates table has no muscle states, so the runs' totals
# differ by the muscles, and the OpenSim policy would decide different rows from them.
abs=$(cd "$data" && pwd)
states_abs=$abs/subject02_running_CMC_states_at_IAA_times.sto
sed -E -e "s#<(model_file|force_set_files|controls_file|external_loads_file)>[[:space:]]*([^<[:space:]]+)[[:space:]]*<#<\1> $abs/\2 <#" \
    -e "s#<states_file>[^<]*</states_file>#<coordinates_file> $states_abs </coordinates_file><speeds_file> $states_abs </speeds_file>#" \
    -e "s#<results_directory>[^<]*<#<results_directory> $out/speeds_file <#" \
    "$data/subject02_Setup_IAA_02_232.xml" >"$out/speeds_setup.xml"
expect 0 "frames: 36" --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --step-interval 1 --all-rows-on --out "$out/run_all_rows"
expect 0 "u replaced by the speeds table" --setup "$out/speeds_setup.xml" --step-interval 1 --all-rows-on
sed -e "s#<speeds_file>[^<]*</speeds_file>##" -e "s#<results_directory>[^<]*<#<results_directory> $out/no_speeds_file <#" \
  "$out/speeds_setup.xml" >"$out/no_speeds_setup.xml"
expect 0 "frames: 36" --setup "$out/no_speeds_setup.xml" --step-interval 1 --all-rows-on
com=subject02_running_arms_InducedAccelerations_center_of_mass.sto
d=$(max_combination "$out/speeds_file/$com" velocity_Y "$out/run_all_rows/$com" velocity_Y -1)
number_at_most "$d" 1e-9 || fail "<speeds_file>: the velocity contribution differs from the states run's by $d"
d=$(max_combination "$out/no_speeds_file/$com" velocity_Y "$out/run_all_rows/$com" velocity_Y -1)
number_above "$d" 1e-3 || fail "without <speeds_file>: spline speeds gave the states run's velocity contribution ($d)"

# Time ranges outside the kinematics are errors naming both ranges (PROVENANCE: states 0.74-1.02 s).
expect 1 "[0.74, 1.02] s" --setup "$data/subject02_Setup_IAA_02_232.xml" \
  --states "$data/subject02_running_CMC_states_at_IAA_times.sto" --t0 0.5 --out "$out/range"
# Joint moments without --forces: inverse dynamics of the IK coordinates (15 Hz, as scripts/demo's
# stance-compare call), the analysis on the inverse dynamics' own q and u. The same moments read back
# with --forces, on the same q and u (--write-states), give the same mass-centre totals to 1e-9.
osim="$data/subject02_running_RRA_cycle02_sim02_07_v232.osim"
ik="$data/subject02_running_arms_ik.mot"
grf="$data/subject02_grf_HiFreq.xml"
expect 0 "joint moments: inverse dynamics of $ik, low-pass 15 Hz" --model "$osim" --loads "$grf" --coordinates "$ik" --lowpass 15 \
  --t0 0.72 --t1 1.42 --contributors joint-moments --out "$out/id" --write-inverse-dynamics "$out/id/id.sto" \
  --write-states "$out/id/states.sto"
grep -qF "contributors: 40 (total, 37 joint moments, gravity, velocity)" "$out/stdout" || fail "inverse dynamics: not 37 joint moments"
# Superposition: every printed residual at most 1e-10.
superposition_within "$out/stdout" 1e-10 || fail "inverse dynamics: superposition residual above 1e-10 or not printed"
grep -q "^time	.*pelvis_tilt_moment_X.*hip_flexion_r_moment_X" "$out/id/stance_InducedAccelerations_center_of_mass.sto" ||
  fail "inverse dynamics: mass-centre columns are not OpenSim's <coordinate>_moment labels"
grep -q "^time	pelvis_tilt_moment	" "$out/id/id.sto" || fail "inverse dynamics: the ID storage lacks OpenSim's labels"
expect 0 "joint moments: $out/id/id.sto" --model "$osim" --loads "$grf" --states "$out/id/states.sto" --forces "$out/id/id.sto" \
  --contributors joint-moments --out "$out/id_forces"
d=$(max_total_difference "$out/id/stance_InducedAccelerations_center_of_mass.sto" "$out/id_forces/stance_InducedAccelerations_center_of_mass.sto")
number_at_most "$d" 1e-9 || fail "inverse dynamics vs --forces: mass-centre totals differ by $d"
# Other kinematics at the same frame times (a 6 Hz low-pass instead of 15 Hz): the totals differ, so
# the comparison above can tell one solution from another.
expect 0 "low-pass 6 Hz" --model "$osim" --loads "$grf" --coordinates "$ik" --lowpass 6 --t0 0.72 --t1 1.42 \
  --contributors joint-moments --out "$out/id_6hz"
d=$(max_total_difference "$out/id/stance_InducedAccelerations_center_of_mass.sto" "$out/id_6hz/stance_InducedAccelerations_center_of_mass.sto")
number_above "$d" 1e-3 || fail "inverse dynamics at 6 and 15 Hz: totals differ by only $d"

# The q, u, u̇ tables way (CMC's Kinematics files of the Rajagopal trial, 47 rows per its headers).
raj=$2/running_rajagopal2016_subject01
expect 0 "frames: 47" --model "$raj/subject01_RRA_Adjusted.osim" --loads "$raj/externalLoads_run.xml" --q "$raj/cmc_Kinematics_q.sto" \
  --u "$raj/cmc_Kinematics_u.sto" --udot "$raj/cmc_Kinematics_dudt.sto" --contributors joint-moments --out "$out/id_tables"
grep -qF "q, u, u̇ tables as given" "$out/stdout" || fail "inverse dynamics from tables: the summary does not say so"
# Usage errors (exit 2): the moments given and computed at once, a filter on tables, missing pieces.
id_args="--model $osim --loads $grf --contributors joint-moments"
expect 2 "--forces gives the joint moments" $id_args --forces "$out/id/id.sto" --q "$ik" --u "$ik" --udot "$ik"
expect 2 "--forces gives the joint moments" $id_args --forces "$out/id/id.sto" --coordinates "$ik" --write-inverse-dynamics "$out/x.sto"
expect 2 "are for --contributors joint-moments" --model "$osim" --loads "$grf" --q "$ik" --u "$ik" --udot "$ik"
expect 2 "--lowpass applies to --coordinates" $id_args --q "$ik" --u "$ik" --udot "$ik" --lowpass 15
expect 2 "--udot is missing" $id_args --q "$ik" --u "$ik"
expect 2 "not both" $id_args --coordinates "$ik" --q "$ik" --u "$ik" --udot "$ik"
expect 2 "not --states" $id_args --states "$data/subject02_running_CMC_states_at_IAA_times.sto"
expect 2 "give --coordinates <IK .mot> or --q, --u and --udot" $id_args
expect 2 "flag --lowpass: must be > 0 Hz" $id_args --coordinates "$ik" --lowpass 0

expect 0 "--strict" --help
expect 0 "--opensim-degrees-for-translations" --help
expect 0 "--format opensim|stance" --help

[ "$failures" -eq 0 ] && echo "all stance-iaa command checks passed"
[ "$failures" -eq 0 ]
