#!/usr/bin/env bash
# Issue 23's floor against glibc's vector math, side by side on this machine.
#
#   benches/libmvec/run.sh [ROUNDS] [REPEATS]      (defaults 3 and 40)
#
# Builds wave_sums.c twice (libmvec: gcc -O3 -ffast-math -march=native -fopenmp-simd;
# scalar libm: gcc -O3 -march=native), checks that the first calls libmvec (_ZGV...) and
# the second does not, builds `profile_run` (release), then runs ROUNDS rounds of:
# libmvec best of REPEATS, scalar libm best of REPEATS/2, `profile_run REPEATS time`
# (fshv's floor, WaveField::floor_workload, interleaved with runs). Prints every round,
# the quietest (smallest) figure of each over the rounds, the checksums (the same sums),
# and the ratio floor / libmvec (issue 23's aim: at most 1.1).
#
# Environment: CC (default gcc), PYTHON (default .venv/bin/python, else python3: writes
# the sea with fshv), CARGO_TARGET_DIR (default target; the C builds go to its libmvec/),
# PROFILE_RUN (a profile_run binary to use instead of building one, e.g. another commit's).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
rounds="${1:-3}"
reps="${2:-40}"
cc="${CC:-gcc}"
py="${PYTHON:-}"
if [[ -z "$py" ]]; then
    if [[ -x .venv/bin/python ]]; then py=.venv/bin/python; else py=python3; fi
fi
tgt="${CARGO_TARGET_DIR:-target}"
out="$tgt/libmvec"
mkdir -p "$out"

"$py" benches/libmvec/components.py >"$out/sea.txt"
"$cc" -O3 -ffast-math -march=native -fopenmp-simd -DLABEL='"libmvec"' \
    benches/libmvec/wave_sums.c -lm -o "$out/wave_sums_libmvec"
"$cc" -O3 -march=native -DLABEL='"scalar libm"' \
    benches/libmvec/wave_sums.c -lm -o "$out/wave_sums_scalar"
vec_calls="$(objdump -d "$out/wave_sums_libmvec" | grep -o '_ZGV[A-Za-z0-9_]*' | sort -u | tr '\n' ' ' || true)"
if [[ -z "$vec_calls" ]]; then
    echo "error: the libmvec build calls no vector math (_ZGV...): not vectorised" >&2
    exit 1
fi
if objdump -d "$out/wave_sums_scalar" | grep -q '_ZGV'; then
    echo "error: the scalar build calls vector math" >&2
    exit 1
fi
echo "libmvec build calls: $vec_calls"
if [[ -n "${PROFILE_RUN:-}" ]]; then
    prof="$PROFILE_RUN"
else
    cargo build --release --quiet -p fshv-core --example profile_run
    prof="$tgt/release/examples/profile_run"
fi

best() { sort -g | head -1; }
lv=() sc=() fl=()
for ((r = 1; r <= rounds; r++)); do
    a="$("$out/wave_sums_libmvec" "$out/sea.txt" "$reps")"
    b="$("$out/wave_sums_scalar" "$out/sea.txt" "$(((reps + 1) / 2))")"
    c="$("$prof" "$reps" time)"
    echo "round $r:"
    echo "  $a"
    echo "  $b"
    echo "  profile_run: ${c//$'\n'/$'\n  profile_run: '}"
    lv+=("$(sed -E 's/^[^,]*, best ([0-9.]+) ms.*/\1/' <<<"$a")")
    sc+=("$(sed -E 's/^[^,]*, best ([0-9.]+) ms.*/\1/' <<<"$b")")
    fl+=("$(head -1 <<<"$c" | sed -E 's/.*best [0-9.]+ \/ ([0-9.]+) ms.*/\1/')")
    ck_c="$(sed -E 's/.*checksum ([-+0-9.e]+).*/\1/' <<<"$a")"
    ck_f="$(tail -1 <<<"$c" | sed -E 's/.*: ([-+0-9.e]+)$/\1/')"
done
l="$(printf '%s\n' "${lv[@]}" | best)"
s="$(printf '%s\n' "${sc[@]}" | best)"
f="$(printf '%s\n' "${fl[@]}" | best)"
echo
echo "quietest of $rounds rounds (best of $reps each, wall clock, as profile_run measures):"
awk -v l="$l" -v s="$s" -v f="$f" -v cc="$ck_c" -v cf="$ck_f" 'BEGIN {
    printf "  libmvec      %7.3f ms\n", l
    printf "  scalar libm  %7.3f ms  (%.2fx libmvec)\n", s, s / l
    printf "  fshv floor   %7.3f ms\n", f
    d = cc - cf; if (d < 0) d = -d
    printf "  checksums (13 digits): C %s, fshv %s (relative difference %.1e)\n", cc, cf, d / (cf < 0 ? -cf : cf)
    printf "  floor / libmvec = %.3f (issue 23 aim: <= 1.1; %s)\n", f / l, (f / l <= 1.1 ? "met" : "not met")
}'
