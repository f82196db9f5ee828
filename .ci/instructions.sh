#!/usr/bin/env bash
# Instruction counts of the standard case under callgrind (docs/PERFORMANCE.md): per full
# evaluation and per optimiser layout, on one thread. Fails when a count grows by more than
# 5 % over the figure committed in .ci/instructions.txt; prints a reminder when it fell by
# more than 5 % (update the figure in the commit that earns it).
#   bash .ci/instructions.sh            check against .ci/instructions.txt
#   bash .ci/instructions.sh --write    measure and write .ci/instructions.txt
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "instructions.sh: valgrind is missing" >&2; exit 2; }

bin=$(cargo build --release --locked --bench instructions --message-format=json 2>/dev/null \
      | grep -o '"executable":"[^"]*instructions[^"]*"' | tail -1 | cut -d'"' -f4)
[ -x "$bin" ] || { echo "instructions.sh: no bench binary" >&2; exit 2; }

# instructions of one run: callgrind's "Collected" total
count() {
    RAYON_NUM_THREADS=1 valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$@" 2>&1 \
        | sed -n 's/.*Collected : \([0-9]*\).*/\1/p' | tail -1
}
# per item: (count(N2) − count(N1)) / (N2 − N1), set-up and re-verification excluded
per_item() {
    local what=$1 n1=$2 n2=$3 a b
    a=$(count "$what" "$n1"); b=$(count "$what" "$n2")
    echo $(( (b - a) / (n2 - n1) ))
}

eval_ir=$(per_item evaluate 20 220)
layout_ir=$(per_item optimise 200 1200)
echo "instructions per standard evaluation: $eval_ir"
echo "instructions per optimiser layout:    $layout_ir"

if [ "${1:-}" = "--write" ]; then
    printf 'evaluate %s\noptimise %s\n' "$eval_ir" "$layout_ir" > .ci/instructions.txt
    echo "written .ci/instructions.txt"
    exit 0
fi

status=0
while read -r what committed; do
    case $what in evaluate) now=$eval_ir ;; optimise) now=$layout_ir ;; *) continue ;; esac
    pct=$(( (now - committed) * 1000 / committed ))   # per mille
    awk -v w="$what" -v c="$committed" -v n="$now" \
        'BEGIN { printf "%-9s committed %d, now %d (%+.1f %%)\n", w, c, n, 100 * (n - c) / c }'
    if [ "$pct" -gt 50 ]; then
        echo "instructions.sh: $what grew by more than 5 % over .ci/instructions.txt" >&2
        status=1
    elif [ "$pct" -lt -50 ]; then
        echo "instructions.sh: $what fell by more than 5 %: update .ci/instructions.txt (bash .ci/instructions.sh --write)"
    fi
done < .ci/instructions.txt
exit $status
