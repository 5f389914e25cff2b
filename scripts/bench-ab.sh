#!/usr/bin/env bash
# Two penumbra binaries measured in turn on the same machine in one run: for each mesh and
# thread count, `penumbra bench --json` of A, then of B, ROUNDS times, alternating which goes
# first; prints each workload's median time per binary and the ratio A/B of the medians
# (above 1: B is faster). Usage: scripts/bench-ab.sh A B [ROUNDS] [REPEATS]
set -euo pipefail
a=${1:?usage: bench-ab.sh A B [ROUNDS] [REPEATS]}
b=${2:?usage: bench-ab.sh A B [ROUNDS] [REPEATS]}
rounds=${3:-3}
repeats=${4:-10}
data="$(dirname "$0")/../../shared/data"
meshes=("$data/bunny/stanford-bunny.obj.gz" "$data/dragon/dragon_vrip_res2.obj.gz" "$data/dragon/dragon_vrip.obj.gz")
out=$(mktemp -d)
for mesh in "${meshes[@]}"; do
  for threads in 1 2; do
    for r in $(seq 1 "$rounds"); do
      order=(a b); [ $((r % 2)) -eq 0 ] && order=(b a)
      for who in "${order[@]}"; do
        bin=$a; [ "$who" = b ] && bin=$b
        "$bin" bench "$mesh" --threads "$threads" --repeats "$repeats" --json 2>/dev/null \
          | sed "s/^/$who $threads $(basename "$mesh") /" >> "$out/lines"
      done
    done
  done
done
python3 - "$out/lines" <<'PY'
import json, sys, statistics, collections
runs = collections.defaultdict(list)
for line in open(sys.argv[1]):
    who, threads, mesh, rest = line.split(' ', 3)
    e = json.loads(rest)
    if e.get('event') == 'rays':
        runs[(mesh, threads, e['kind'], who)].append(e['median_s'])
keys = sorted({k[:3] for k in runs})
print(f"{'mesh':28} thr {'workload':8} {'A median s':>11} {'B median s':>11}  A/B")
for mesh, threads, kind in keys:
    a = statistics.median(runs[(mesh, threads, kind, 'a')])
    b = statistics.median(runs[(mesh, threads, kind, 'b')])
    print(f"{mesh:28} {threads:>3} {kind:8} {a:11.5f} {b:11.5f}  {a / b:.3f}")
PY
