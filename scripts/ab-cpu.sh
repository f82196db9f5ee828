#!/usr/bin/env bash
# CPU time per standard evaluation of two builds, alternated, for A/B comparisons on a host
# whose speed swings within minutes (docs/PERFORMANCE.md, "Fourteenth session").
#
#   scripts/ab-cpu.sh BIN_A BIN_B [ROUNDS] [N]      (defaults: 30 rounds, 5 000 evaluations)
#
# BIN_A and BIN_B are binaries of `benches/instructions.rs` (`cargo bench --bench
# instructions --no-run` prints the path; copy it away before building the other side).
# Each round runs `BIN evaluate N` on one thread under time(1) for A, then for B, and takes
# (user + system) / N: the set-up (parsing the photometry, building the scheme) is included,
# and time(1)'s 10 ms resolution is 2 µs per evaluation at N = 5 000. Prints, per build, the
# minimum, first quartile and median over the rounds, then the median and quartiles of the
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
command -v /usr/bin/time >/dev/null || { echo "ab-cpu: needs /usr/bin/time (Debian: time)" >&2; exit 2; }

# CPU µs per evaluation of one run of BIN.
cpu_per_evaluation() {
  { RAYON_NUM_THREADS=1 /usr/bin/time -f '%U %S' "$1" evaluate "$n" >/dev/null; } 2>&1 \
    | tail -1 | awk -v n="$n" '{printf "%.2f\n", ($1 + $2) * 1e6 / n}'
}

ta=()
tb=()
for _ in $(seq "$rounds"); do
  ta+=("$(cpu_per_evaluation "$a")")
  tb+=("$(cpu_per_evaluation "$b")")
done

# min, q1 and median of the numbers on stdin
summary() { sort -n | awk '{v[NR] = $1} END {printf "min %.1f q1 %.1f median %.1f", v[1], v[int(NR / 4) + 1], v[int(NR / 2) + 1]}'; }
echo "A $(printf '%s\n' "${ta[@]}" | summary) µs per evaluation ($a)"
echo "B $(printf '%s\n' "${tb[@]}" | summary) µs per evaluation ($b)"
paste -d' ' <(printf '%s\n' "${ta[@]}") <(printf '%s\n' "${tb[@]}") \
  | awk '{print $2 / $1}' | sort -n \
  | awk '{r[NR] = $1} END {printf "ratio B/A per round: median %.3f, quartiles %.3f and %.3f (%d rounds)\n", r[int(NR / 2) + 1], r[int(NR / 4) + 1], r[int(3 * NR / 4) + 1], NR}'
