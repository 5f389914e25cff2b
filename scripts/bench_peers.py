#!/usr/bin/env python3
"""penumbra against every peer, in one run: Intel Embree 3 and Embree 4.4 (single rays and
16-ray packets), tinybvh 1.6.7 (BVH8_CPU, BuildHQ) and `penumbra bench`, on the same meshes,
camera, light and rays; then the whole-process comparison with POV-Ray 3.7
(scripts/whole_process.py). Builds every peer first (../shared/peers/*: apt-get libembree-dev,
the embreex wheel, g++), then runs the programs in turn, mesh by mesh, round by round, one
thread pinned to core 0 and then two threads, so that slow spells of the machine fall on all
alike. Prints the BENCHMARKS.md tables: each row the median over rounds of penumbra's figure
over the best peer's in the same round.

Usage: scripts/bench_peers.py [--rounds N] [--repeats N] [--no-povray] [MESH ...]
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(ROOT, "..", "shared")
PEERS = os.path.join(SHARED, "peers")
OUT = os.path.join(ROOT, "target", "bench-peers")
BIN = os.path.join(ROOT, "target", "peers")
PENUMBRA = os.path.join(ROOT, "target", "release", "penumbra")
MESHES = ["bunny/stanford-bunny.obj.gz", "dragon/dragon_vrip_res2.obj.gz",
          "dragon/dragon_vrip.obj.gz", "sibenik/sibenik.obj.gz"]
KINDS = ("primary", "shadow", "random")


def sh(cmd, **kw):
    """Runs a command, failing loudly."""
    return subprocess.run(cmd, check=True, **kw)


def build():
    """Builds the three native peers and penumbra."""
    if not os.path.exists("/usr/include/embree3/rtcore.h"):
        sh(["apt-get", "update", "-qq"])
        sh(["apt-get", "install", "-y", "-qq", "libembree-dev"])
    os.makedirs(BIN, exist_ok=True)
    for script, name in (("build.sh", "embree_native"), ("embree4/build.sh", "embree4_native"),
                         ("tinybvh/build.sh", "tinybvh_native")):
        if not os.path.exists(os.path.join(BIN, name)):
            sh(["bash", os.path.join(PEERS, script), os.path.join(BIN, name)])
    sh(["cargo", "build", "--release", "-q"], cwd=ROOT)


def run(cmd, threads, path):
    """Runs one benchmark (pinned to core 0 for one thread) and returns its JSON events."""
    pin = ["taskset", "-c", "0"] if threads == 1 else []
    out = sh(pin + cmd, capture_output=True, text=True).stdout
    with open(path, "a") as f:
        f.write(out)
    return [json.loads(l) for l in out.splitlines() if l.startswith("{")]


def programs(mesh, threads, repeats):
    """Each program's command line for one mesh and thread count."""
    t = str(threads)
    r = str(repeats)
    return {
        "Embree 3": [os.path.join(BIN, "embree_native"), mesh, "--threads", t, "--packets", "16",
                     "--repeats", r, "--build-repeats", r],
        "Embree 4": [os.path.join(BIN, "embree4_native"), mesh, "--threads", t, "--packets", "16",
                     "--repeats", r, "--build-repeats", r],
        "tinybvh": [os.path.join(BIN, "tinybvh_native"), mesh, "--layouts", "bvh8", "--builders",
                    "hq", "--threads", t, "--repeats", r],
        "penumbra": [PENUMBRA, "bench", mesh, "--threads", t, "--repeats", r, "--json"],
    }


def rates(events, kind):
    """Every (api, Mrays/s) a peer's run reports for a kind of ray."""
    return [(e.get("api", "penumbra"), e.get("mrays_per_s_best", e.get("mrays_best")))
            for e in events if e["event"] == "rays" and e["kind"] == kind]


def main():
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("meshes", nargs="*", default=[os.path.join(SHARED, "data", m) for m in MESHES])
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--no-povray", action="store_true")
    a = p.parse_args()
    build()
    shutil.rmtree(OUT, ignore_errors=True)
    os.makedirs(OUT)
    rays, builds, memory, render = [], [], [], []
    for mesh in a.meshes:
        name = os.path.basename(mesh).split(".")[0]
        got = {}
        for r in range(a.rounds):
            for t in (1, 2):
                for prog, cmd in programs(mesh, t, a.repeats).items():
                    path = os.path.join(OUT, f"{name}.{prog.replace(' ', '')}.{t}.jsonl")
                    got[(r, t, prog)] = run(cmd, t, path)
            # The build `render` picks for the peers' frame (1024², one sample, one shadowed
            # light: 2.1 M rays, under 32 per triangle on every mesh here).
            quick = run([PENUMBRA, "bench", mesh, "--workload", "build", "--bvh-preset",
                         "morton", "--repeats", str(a.repeats), "--json"], 2,
                        os.path.join(OUT, f"{name}.morton.jsonl"))
            got[(r, 2, "morton")] = quick
        for t in (1, 2):
            for kind in KINDS:
                ratios, best_names, ours_rates = [], [], []
                for r in range(a.rounds):
                    ours = rates(got[(r, t, "penumbra")], kind)[0][1]
                    peers = []
                    for prog in ("Embree 3", "Embree 4", "tinybvh"):
                        for api, mr in rates(got[(r, t, prog)], kind):
                            # Every API a peer reports for this kind (random rays: single
                            # rays only, the peers having no packets for them).
                            peers.append((mr, f"{prog} {api}"))
                    best = max(peers)
                    ratios.append(ours / best[0])
                    best_names.append(best[1])
                    ours_rates.append(ours)
                rays.append(f"| {name} | {t} | {kind} | {statistics.median(ours_rates):.2f} | "
                            f"{max(set(best_names), key=best_names.count)} | "
                            f"{statistics.median(ratios):.2f}× ({min(ratios):.2f}–{max(ratios):.2f}) |")
            rr = [next(e for e in got[(r, t, "penumbra")] if e["event"] == "rays"
                       and e["kind"] == "render")["vs_trace_only"] for r in range(a.rounds)]
            render.append(f"| {name} | {t} | {statistics.median(rr):.2f}× |")
        eb = lambda prog, r: next(e for e in got[(r, 2, prog)] if e["event"] == "build")
        ours_b = [eb("penumbra", r)["best_s"] for r in range(a.rounds)]
        quick_b = [next(e for e in got[(r, 2, "morton")] if e["event"] == "build")["best_s"]
                  for r in range(a.rounds)]
        emb = [min(eb("Embree 3", r)["best_commit_s"], eb("Embree 4", r)["best_commit_s"])
               for r in range(a.rounds)]
        tb = [eb("tinybvh", r)["best_build_s"] for r in range(a.rounds)]
        med = statistics.median
        builds.append(f"| {name} | {med(emb):.3f} | {med(tb):.3f} | {med(ours_b):.3f} | "
                      f"{med([o / e for o, e in zip(ours_b, emb)]):.2f}× | {med(quick_b):.3f} | "
                      f"{med([o / e for o, e in zip(quick_b, emb)]):.2f}× "
                      f"({min(q / e for q, e in zip(quick_b, emb)):.2f}–"
                      f"{max(q / e for q, e in zip(quick_b, emb)):.2f}) |")
        peak = lambda prog: med([next(e for e in got[(r, 1, prog)] if e["event"] == "memory")
                                 ["peak_rss_kb"] / 1024 for r in range(a.rounds)])
        memory.append(f"| {name} | {peak('Embree 3'):.0f} | {peak('Embree 4'):.0f} | "
                      f"{peak('tinybvh'):.0f} | {peak('penumbra'):.0f} |")
    print("| mesh | threads | rays | penumbra Mrays/s | best peer (most rounds) | penumbra / best peer, median (range) |")
    print("|---|---|---|---|---|---|")
    print("\n".join(rays))
    print("\n| mesh | threads | shaded frame / trace-only |\n|---|---|---|")
    print("\n".join(render))
    print("\n| mesh | Embree build, best of 3 and 4 (s, 2 threads) | tinybvh BuildHQ (s) | penumbra bench build, its --bvh-preset (medium by default) (s) | / Embree | penumbra morton, render's build for this frame (s) | morton / Embree, median (range) |")
    print("|---|---|---|---|---|---|---|")
    print("\n".join(builds))
    print("\n| mesh | Embree 3 peak RSS (MiB) | Embree 4 | tinybvh | penumbra bench |\n|---|---|---|---|---|")
    print("\n".join(memory), flush=True)
    if not a.no_povray:
        if not shutil.which("povray"):
            sh(["apt-get", "install", "-y", "-qq", "povray"])
        sh([sys.executable, os.path.join(ROOT, "scripts", "whole_process.py"),
            "--rounds", str(a.rounds)])


if __name__ == "__main__":
    main()
