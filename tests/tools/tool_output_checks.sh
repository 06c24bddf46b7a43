# The parsers that tests/tools/test_stance_iaa_tool.sh applies to stance-iaa's output, sourced by it, and
# their self-test on lines and files made to pass and to fail (a parser that cannot fail is caught
# there). Run as a test of its own: sh tool_output_checks.sh --self-test <scratch directory>.
# POSIX sh and awk (Debian's mawk): numbers are read only after their labels and only if they are
# numbers, because awk reads a word as 0.

# A finite number in decimal or exponent form; empty strings, words, nan and inf are not.
number_re='^[-+]?([0-9]+[.]?[0-9]*|[.][0-9]+)([eE][-+]?[0-9]+)?$'

# number_at_most <x> <limit>, number_above <x> <limit>: whether <x> is a number (number_re) and
# compares so; anything that is not a number fails both.
number_at_most() { awk -v x="$1" -v limit="$2" -v re="$number_re" 'BEGIN { exit !(x ~ re && x + 0 <= limit + 0) }'; }
number_above() { awk -v x="$1" -v limit="$2" -v re="$number_re" 'BEGIN { exit !(x ~ re && x + 0 > limit + 0) }'; }

# superposition_within <file> <limit>: the file has exactly one line
#   max superposition residual: q̈ <x>, mass centre <y> m/s^2, reactions <z> N or N m
# and each residual, read after its label (not by field number), is a number in [0, <limit>].
superposition_within() {
  awk -v limit="$2" -v re="$number_re" '
    function residual(label,   head) {
      head = length(label) + 3  # "[:,] " before the label and " " after it
      if (!match(line, "[:,] " label " [^ ,]+")) return "missing"
      return substr(line, RSTART + head, RLENGTH - head)
    }
    function ok(x) { return x ~ re && x + 0 >= 0 && x + 0 <= limit + 0 }
    /^max superposition residual:/ { lines++; line = $0 }
    END { exit !(lines == 1 && ok(residual("q̈")) && ok(residual("mass centre")) && ok(residual("reactions"))) }' "$1"
}

# max_total_difference <file a> <file b>: max |a - b| over the total_X/Y/Z columns of two
# center_of_mass storages, "nan" unless both files can be read, have the three columns and the same
# times, and hold a number in every one of those entries.
max_total_difference() {
  awk -F '\t' -v re="$number_re" '
    FNR == 1 { file++; state = 0 }
    state == 0 && $1 == "endheader" { state = 1; next }
    state == 1 { n = 0; for (i = 1; i <= NF; i++) if ($i ~ /^total_[XYZ]$/) col[file, ++n] = i; cols[file] = n; state = 2; next }
    state == 2 && NF > 1 {
      r = ++rows[file]; t[file, r] = $1
      for (k = 1; k <= 3; k++) { v[file, r, k] = $(col[file, k]); if (v[file, r, k] !~ re) bad = 1 }
    }
    END {
      if (file != 2 || bad || cols[1] != 3 || cols[2] != 3 || rows[1] != rows[2] || rows[1] == 0) { print "nan"; exit }
      m = 0
      for (r = 1; r <= rows[1]; r++) {
        if (t[1, r] != t[2, r]) { print "nan"; exit }
        for (k = 1; k <= 3; k++) { d = v[1, r, k] - v[2, r, k]; if (d < 0) d = -d; if (d > m) m = d }
      }
      printf "%.3g\n", m
    }' "$1" "$2" 2>/dev/null || echo nan
}

# decimals_are <storage> <N>: every data cell after the label line (time included) is a fixed-point
# number with exactly N decimal places, optionally right-aligned with blanks (OpenSim's "%<N+8>.<N>lf"),
# and there is at least one row.
decimals_are() {
  awk -F '\t' -v n="$2" '
    state == 0 && $1 == "endheader" { state = 1; next }
    state == 1 { state = 2; next }
    state == 2 && NF > 0 {
      rows++
      for (i = 1; i <= NF; i++) {
        c = $i; sub(/^ +/, "", c)
        if (c !~ /^-?[0-9]+[.][0-9]+$/ || length(c) - index(c, ".") != n + 0) bad++
      }
    }
    END { exit !(rows > 0 && bad == 0) }' "$1"
}

# max_combination <storage a> <label a> <storage b> <label b> <sign>: max |a + sign * b| over the rows
# of two storages (the same file twice for two of its columns), "nan" unless both columns exist, the
# files have the same rows and times, and every entry is a number (after any leading blanks).
max_combination() {
  awk -F '\t' -v la="$2" -v lb="$4" -v sign="$5" -v re="$number_re" '
    FNR == 1 { file++; state = 0 }
    state == 0 && $1 == "endheader" { state = 1; next }
    state == 1 { want = file == 1 ? la : lb; for (i = 1; i <= NF; i++) if ($i == want) col[file] = i; state = 2; next }
    state == 2 && NF > 1 {
      r = ++rows[file]; t[file, r] = $1 + 0; x = $(col[file]); sub(/^ +/, "", x); v[file, r] = x
      if (!col[file] || x !~ re) bad = 1
    }
    END {
      if (file != 2 || bad || !col[1] || !col[2] || rows[1] != rows[2] || rows[1] == 0) { print "nan"; exit }
      m = 0
      for (r = 1; r <= rows[1]; r++) {
        if (t[1, r] != t[2, r]) { print "nan"; exit }
        d = v[1, r] + sign * v[2, r]; if (d < 0) d = -d; if (d > m) m = d
      }
      printf "%.3g\n", m
    }' "$1" "$3" 2>/dev/null || echo nan
}

# tool_output_checks_self_test <scratch directory>: each parser passes what it must pass and fails
# what it must fail; reports through the caller's fail().
tool_output_checks_self_test() {
  st_dir=$1
  mkdir -p "$st_dir"
  st_good="max superposition residual: q̈ 1.234e-15, mass centre 2.000e-16 m/s^2, reactions 4.500e-13 N or N m"
  printf '%s\n' "summary" "$st_good" >"$st_dir/good.txt"
  superposition_within "$st_dir/good.txt" 1e-10 || fail "self-test: the superposition parser rejects a good line"
  superposition_within "$st_dir/good.txt" 1e-16 && fail "self-test: the superposition parser takes 1.234e-15 for at most 1e-16"
  for st_bad in "q̈ 5.000e+03, mass centre 2.000e-16 m/s^2, reactions 4.500e-13 N or N m" \
                "q̈ 1.234e-15, mass centre 7.000e+02 m/s^2, reactions 4.500e-13 N or N m" \
                "q̈ 1.234e-15, mass centre 2.000e-16 m/s^2, reactions 9.000e+05 N or N m" \
                "q̈ nan, mass centre 2.000e-16 m/s^2, reactions 4.500e-13 N or N m" \
                "q̈ 1.234e-15, mass centre -nan m/s^2, reactions 4.500e-13 N or N m" \
                "q̈ 1.234e-15, mass centre 2.000e-16 m/s^2, reactions inf N or N m" \
                "q̈ -1.000e+00, mass centre 2.000e-16 m/s^2, reactions 4.500e-13 N or N m" \
                "q̈ 1.234e-15, mass centre 2.000e-16 m/s^2"; do
    printf '%s\n' "max superposition residual: $st_bad" >"$st_dir/bad.txt"
    superposition_within "$st_dir/bad.txt" 1e-10 && fail "self-test: the superposition parser accepts '$st_bad'"
  done
  printf '%s\n' "summary" >"$st_dir/none.txt"
  superposition_within "$st_dir/none.txt" 1e-10 && fail "self-test: the superposition parser accepts output without the line"
  printf '%s\n' "$st_good" "$st_good" >"$st_dir/twice.txt"
  superposition_within "$st_dir/twice.txt" 1e-10 && fail "self-test: the superposition parser accepts the line twice"

  # Storages of two rows whose second total_X is $2.
  st_storage() {
    printf 'center_of_mass\nendheader\ntime\tgravity_X\ttotal_X\ttotal_Y\ttotal_Z\n' >"$1"
    printf '0.1\t1\t0.5\t-9.81\t0.25\n0.2\t1\t%s\t-9.5\t0.125\n' "$2" >>"$1"
  }
  st_storage "$st_dir/a.sto" 0.75
  st_storage "$st_dir/same.sto" 0.75
  st_storage "$st_dir/other.sto" 0.76
  st_storage "$st_dir/nan_a.sto" nan
  st_storage "$st_dir/nan_b.sto" nan
  st_d=$(max_total_difference "$st_dir/a.sto" "$st_dir/same.sto")
  number_at_most "$st_d" 1e-9 || fail "self-test: identical storages differ by '$st_d'"
  st_d=$(max_total_difference "$st_dir/a.sto" "$st_dir/other.sto")
  number_at_most "$st_d" 1e-9 && fail "self-test: storages 0.01 apart differ by only '$st_d'"
  number_above "$st_d" 1e-3 || fail "self-test: storages 0.01 apart differ by '$st_d', not above 1e-3"
  st_d=$(max_total_difference "$st_dir/nan_a.sto" "$st_dir/nan_b.sto")
  number_at_most "$st_d" 1e-9 && fail "self-test: storages of nan totals compare equal ('$st_d')"
  st_d=$(max_total_difference "$st_dir/a.sto" "$st_dir/missing.sto")
  number_at_most "$st_d" 1e-9 && fail "self-test: a missing storage compares equal ('$st_d')"
  number_at_most "" 1 && fail "self-test: an empty value is taken for a number"
  number_at_most "nan" 1 && fail "self-test: nan is taken for a number"
  number_above "1e-2" 1e-3 || fail "self-test: 1e-2 is not above 1e-3"
  number_at_most "1e-2" 1e-3 && fail "self-test: 1e-2 is taken for at most 1e-3"

  # Fixed-point cells: 3 decimals (padded or not) pass; 2 or 4 decimals, exponents, words fail.
  st_fixed() { printf 'r\nendheader\ntime\ta_Fy\tb_Fy\n' >"$1"; printf '%s\n' "$2" "$3" >>"$1"; }
  st_fixed "$st_dir/fixed.sto" "   0.100	 700.250	-700.250" "   0.200	  -0.000	   0.000"
  decimals_are "$st_dir/fixed.sto" 3 || fail "self-test: 3-decimal cells are not taken for 3 decimals"
  decimals_are "$st_dir/fixed.sto" 4 && fail "self-test: 3-decimal cells are taken for 4 decimals"
  for st_bad in "0.10	700.250	-700.250" "0.100	700.2500	-700.250" "0.100	7.0025e2	-700.250" "0.100	nan	-700.250" \
                "0.100	700	-700.250"; do
    st_fixed "$st_dir/fixed_bad.sto" "$st_bad" "   0.200	  -0.000	   0.000"
    decimals_are "$st_dir/fixed_bad.sto" 3 && fail "self-test: decimals_are takes '$st_bad' for 3 decimals"
  done
  printf 'r\nendheader\ntime\ta_Fy\n' >"$st_dir/no_rows.sto"
  decimals_are "$st_dir/no_rows.sto" 3 && fail "self-test: decimals_are accepts a file without rows"
  # Two sides that cancel, one that does not, a missing label, a missing file.
  st_d=$(max_combination "$st_dir/fixed.sto" a_Fy "$st_dir/fixed.sto" b_Fy 1)
  number_at_most "$st_d" 0 || fail "self-test: equal and opposite columns sum to '$st_d'"
  st_fixed "$st_dir/fixed_off.sto" "   0.100	 700.250	-700.000" "   0.200	  -0.000	   0.000"
  st_d=$(max_combination "$st_dir/fixed_off.sto" a_Fy "$st_dir/fixed_off.sto" b_Fy 1)
  number_above "$st_d" 0.2 || fail "self-test: columns 0.25 apart sum to '$st_d'"
  st_d=$(max_combination "$st_dir/fixed.sto" a_Fy "$st_dir/fixed_off.sto" a_Fy -1)
  number_at_most "$st_d" 0 || fail "self-test: the same column of two files differs by '$st_d'"
  st_d=$(max_combination "$st_dir/fixed.sto" a_Fy "$st_dir/fixed.sto" c_Fy 1)
  number_at_most "$st_d" 1e9 && fail "self-test: a missing label gives '$st_d'"
  st_d=$(max_combination "$st_dir/fixed.sto" a_Fy "$st_dir/missing.sto" a_Fy 1)
  number_at_most "$st_d" 1e9 && fail "self-test: a missing file gives '$st_d'"
  return 0
}

if [ "${1:-}" = "--self-test" ]; then
  set -u
  failures=0
  fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
  tool_output_checks_self_test "$2"
  [ "$failures" -eq 0 ] && echo "all self-tests of the output parsers passed"
  [ "$failures" -eq 0 ]
  exit
fi
