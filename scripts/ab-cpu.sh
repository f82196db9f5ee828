#!/usr/bin/env bash
# CPU time per standard evaluation of two builds, alternated, for A/B comparisons on a host
# whose speed swings within minutes (docs/PERFORMANCE.md, "Fourteenth session").
#
#   scripts/ab-cpu.sh BIN_A BIN_B [ROUNDS] [N]      (defaults: 30 rounds, 5 000 evaluations)
#
# BIN_A and BIN_B are binaries of `benches/instructions.rs` (`cargo bench --bench
# instructions --no-run` prints the path; copy it away before building the other side).
# Each round runs `BIN evaluate N` on one thread for both builds, A then B in odd rounds and
# B then A in even ones (so that neither always runs first), and takes the child's user +
# system CPU time from the shell's `times` (1 ms resolution, 0.2 µs per evaluation at
# N = 5 000; time(1)'s 10 ms steps would be 2 µs) divided by N: the set-up (parsing the photometry,
# building the scheme, ≈ 0.5 % of the instructions at N = 5 000) is included. Prints, per build, the minimum,
# first quartile and median over the rounds, then the median and quartiles of the
# per-round ratios B/A: two runs a second apart see the same state of the host, so the
# ratio varies far less than either time.
set -euo pipefail
a=${1:?BIN_A}
b=${2:?BIN_B}
rounds=${3:-30}
n=${4:-5000}
for bin in "$a" "$b"; do
  [ -x "$bin" ] || { echo "ab-cpu: $bin is not an executable" >&2; exit 2; }
done
case "$rounds$n" in
  *[!0-9]*) echo "ab-cpu: ROUNDS and N must be whole numbers" >&2; exit 2 ;;
esac
[ "$rounds" -ge 1 ] && [ "$n" -ge 1 ] || { echo "ab-cpu: ROUNDS and N must be at least 1" >&2; exit 2; }

# CPU µs per evaluation of one run of BIN: user + system of the child, from the shell's
# `times` (millisecond resolution) in a subshell that has run nothing else.
cpu_per_evaluation() {
  (
    RAYON_NUM_THREADS=1 "$1" evaluate "$n" >/dev/null
    times
  ) | tail -1 | awk -v n="$n" '
    # "0m0.170s 0m0.004s": minutes and seconds of user and system time
    function sec(t) { split(t, p, /[ms]/); return p[1] * 60 + p[2] }
    {printf "%.3f\n", (sec($1) + sec($2)) * 1e6 / n}'
}

ta=()
tb=()
for i in $(seq "$rounds"); do
  if [ $((i % 2)) -eq 1 ]; then
    ta+=("$(cpu_per_evaluation "$a")")
    tb+=("$(cpu_per_evaluation "$b")")
  else
    tb+=("$(cpu_per_evaluation "$b")")
    ta+=("$(cpu_per_evaluation "$a")")
  fi
done

# min, q1 and median (the upper one for an even count) of the numbers on stdin
summary() { sort -n | awk '{v[NR] = $1} END {printf "min %.2f q1 %.2f median %.2f", v[1], v[int(NR / 4) + 1], v[int(NR / 2) + 1]}'; }
echo "A $(printf '%s\n' "${ta[@]}" | summary) µs per evaluation ($a)"
echo "B $(printf '%s\n' "${tb[@]}" | summary) µs per evaluation ($b)"
paste -d' ' <(printf '%s\n' "${ta[@]}") <(printf '%s\n' "${tb[@]}") \
  | awk '{print $2 / $1}' | sort -n \
  | awk '{r[NR] = $1} END {printf "ratio B/A per round: median %.3f, quartiles %.3f and %.3f (%d rounds)\n", r[int(NR / 2) + 1], r[int(NR / 4) + 1], r[int(3 * NR / 4) + 1], NR}'
