#!/usr/bin/env bash
# Builds the Embree peer and penumbra, then measures both on the same meshes, interleaved, in one
# run, and prints the BENCHMARKS.md table. Usage: scripts/bench-vs-embree.sh [REPEATS]
# Needs: apt-get install -y libembree-dev (done here if missing), ../shared beside the checkout.
set -euo pipefail
cd "$(dirname "$0")/.."
repeats=${1:-10}
shared=../shared
out=target/bench-vs-embree
mkdir -p "$out"
if ! [ -e /usr/include/embree3/rtcore.h ]; then
  apt-get update -qq && apt-get install -y -qq libembree-dev
fi
bash "$shared/peers/build.sh" target/peers/embree_native
cargo build --release -q
meshes=(bunny/stanford-bunny.obj.gz dragon/dragon_vrip_res2.obj.gz dragon/dragon_vrip.obj.gz)
for m in "${meshes[@]}"; do
  name=$(basename "$m" .obj.gz)
  # Interleaved: peer, penumbra, for each mesh; 1 thread pinned to core 0, then 2 threads.
  taskset -c 0 target/peers/embree_native "$shared/data/$m" --threads 1 --packets 16 --repeats "$repeats" > "$out/$name.embree1.jsonl"
  taskset -c 0 target/release/penumbra bench "$shared/data/$m" --threads 1 --repeats "$repeats" --json > "$out/$name.penumbra1.jsonl"
  target/peers/embree_native "$shared/data/$m" --threads 2 --packets 16 --repeats "$repeats" --build-repeats "$repeats" > "$out/$name.embree2.jsonl"
  target/release/penumbra bench "$shared/data/$m" --threads 2 --repeats "$repeats" --json > "$out/$name.penumbra2.jsonl"
  target/release/penumbra bench "$shared/data/$m" --workload build --bvh-preset fastest --repeats "$repeats" --json > "$out/$name.fastest.jsonl"
  # Scaling: 1 and 2 threads taking turns round by round in one process, twice the repeats.
  target/release/penumbra bench "$shared/data/$m" --threads 1,2 --repeats $((2 * repeats)) --json > "$out/$name.scaling.jsonl"
done
python3 - "$out" "${meshes[@]}" <<'PY'
import json, sys, os
out, meshes = sys.argv[1], sys.argv[2:]
def load(p):
    return [json.loads(l) for l in open(p) if l.strip().startswith("{")]
print("| mesh | threads | workload | Embree single-ray | Embree 16-ray packets | penumbra | penumbra / Embree single | agreement |")
print("|---|---|---|---|---|---|---|---|")
for m in meshes:
    name = os.path.basename(m).replace(".obj.gz", "")
    for t in (1, 2):
        e = load(f"{out}/{name}.embree{t}.jsonl")
        p = load(f"{out}/{name}.penumbra{t}.jsonl")
        checks = {(c["kind"], c.get("api")): c for c in e if c["event"] == "check"}
        for kind, api1, api16 in (("primary", "rtcIntersect1", "rtcIntersect16"),
                                  ("shadow", "rtcOccluded1", "rtcOccluded16"),
                                  ("random", "rtcIntersect1", None)):
            single = next(r for r in e if r["event"] == "rays" and r["kind"] == kind and r["api"] == api1)
            packet = next((r for r in e if r["event"] == "rays" and r["kind"] == kind and r["api"] == api16), None)
            ours = next(r for r in p if r["event"] == "rays" and r["kind"] == kind)
            c = checks.get((kind, None), {})
            if kind == "primary":
                agree = f"hits {ours['hits']} vs {c.get('hits')}"
            elif kind == "shadow":
                agree = f"occluded {ours['occluded']} vs {c.get('occluded')}"
            else:
                one = ours["one_by_one_mrays_best"]
                agree = (f"hit fraction {ours['hit_fraction']:.4f} vs {c.get('hit_fraction')}; "
                         f"one ray at a time {one:.2f} ({one / single['mrays_per_s_best']:.2f}×)")
            pk = f"{packet['mrays_per_s_best']:.2f}" if packet else "–"
            print(f"| {name} | {t} | {kind} | {single['mrays_per_s_best']:.2f} | {pk} | {ours['mrays_best']:.2f} | "
                  f"{ours['mrays_best'] / single['mrays_per_s_best']:.2f}× | {agree} |")
        render = next(r for r in p if r["event"] == "rays" and r["kind"] == "render")
        print(f"| {name} | {t} | render (shaded frame) | – | – | {render['mrays_best']:.2f} | "
              f"{render['vs_trace_only']:.2f}× of trace-only | |")
print()
print("| mesh | Embree build (s, all threads) | penumbra build, medium (s) | of which obvhs binary BVH | SAH cost | penumbra build, fastest (s) | SAH cost | fastest / Embree | penumbra bytes/triangle | Embree peak RSS (MiB) | penumbra peak RSS (MiB) |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for m in meshes:
    name = os.path.basename(m).replace(".obj.gz", "")
    e = load(f"{out}/{name}.embree2.jsonl")
    p = load(f"{out}/{name}.penumbra2.jsonl")
    eb = next(r for r in e if r["event"] == "build")
    em = next(r for r in e if r["event"] == "memory")
    pb = next(r for r in p if r["event"] == "build")
    pm = next(r for r in p if r["event"] == "memory")
    pf = next(r for r in load(f"{out}/{name}.fastest.jsonl") if r["event"] == "build")
    print(f"| {name} | {eb['best_commit_s']:.3f} | {pb['best_s']:.3f} | {pb['binary_bvh_s']:.3f} | {pb['sah_cost']:.2f} | "
          f"{pf['best_s']:.3f} | {pf['sah_cost']:.2f} | {pf['best_s'] / eb['best_commit_s']:.2f}× | "
          f"{pm['bytes_per_triangle']:.0f} | {em['peak_rss_kb'] / 1024:.0f} | {pm['peak_rss_kb'] / 1024:.0f} |")
print()
print("| mesh | workload | penumbra 2 threads / 1, taking turns in one process | penumbra, the table's separate runs | Embree, the table's separate runs |")
print("|---|---|---|---|---|")
for m in meshes:
    name = os.path.basename(m).replace(".obj.gz", "")
    sc = {r["kind"]: r["vs_one_thread"] for r in load(f"{out}/{name}.scaling.jsonl") if r["event"] == "scaling"}
    runs = {t: load(f"{out}/{name}.penumbra{t}.jsonl") for t in (1, 2)}
    peer = {t: load(f"{out}/{name}.embree{t}.jsonl") for t in (1, 2)}
    def best(rows, kind, api=None):
        r = next(r for r in rows if r["event"] == "rays" and r["kind"] == kind and r.get("api") == api)
        return r["mrays_per_s_best"] if api else r["mrays_best"]
    for kind, api in (("primary", "rtcIntersect1"), ("shadow", "rtcOccluded1"), ("random", "rtcIntersect1"), ("render", None)):
        ours = best(runs[2], kind) / best(runs[1], kind)
        theirs = f"{best(peer[2], kind, api) / best(peer[1], kind, api):.2f}×" if api else "–"
        print(f"| {name} | {kind} | {sc[kind]:.2f}× | {ours:.2f}× | {theirs} |")
PY
