#!/usr/bin/env python3
"""Whole-process time to the image: penumbra `render` against POV-Ray 3.7 on the same mesh,
camera and light (../shared/peers/povray_render.py's: 1024², one shadowed point light, flat
shading, one sample), each timed from spawn to exit, in rounds that take turns so that the
machine's slow spells fall on every program alike.

penumbra runs three ways: with no cache (a first render, loading and building), writing a
fresh cache (a first render as a user gets it by default), and from a warm cache (a second
render: another camera or light, the same meshes), in an order that turns round by round.
Prints a Markdown table of medians and the
median per-round ratios against POV-Ray.

Usage: scripts/whole_process.py [--rounds N] [MESH ...]   (needs `apt-get install povray`)
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.path.join(ROOT, "..", "shared")
PEER = os.path.join(SHARED, "peers", "povray_render.py")
PENUMBRA = os.path.join(ROOT, "target", "release", "penumbra")
MESHES = ["bunny/stanford-bunny.obj.gz", "dragon/dragon_vrip.obj.gz"]


def povray(mesh, threads, work):
    """POV-Ray's wall time for one render, and the scene (camera, light) it used."""
    out = subprocess.run(
        [sys.executable, PEER, mesh, "--variants", "shadowed", "--threads", str(threads),
         "--repeats", "1", "--build-dir", work, "--out-dir", work],
        check=True, capture_output=True, text=True).stdout
    events = [json.loads(line) for line in out.splitlines() if line.startswith("{")]
    scene = next(e for e in events if e["event"] == "scene")
    render = next(e for e in events if e["event"] == "render")
    if render["rc"] != 0:
        sys.exit(f"POV-Ray failed: {render.get('tail', '')}")
    return render["wall_s"], scene


def penumbra_scene(mesh, scene, path):
    """Writes the penumbra scene of POV-Ray's: white, ambient 0.1, diffuse 0.7, Phong 0.3
    (POV-Ray's ambient is ambient × pigment, so ka = 1 under Ia = 0.1; its phong is V·R)."""
    v = lambda xs: "[" + ", ".join(repr(float(x)) for x in xs) + "]"
    with open(path, "w") as f:
        f.write(f"""ambient = [0.1, 0.1, 0.1]
[camera]
eye = {v(scene['eye'])}
target = {v(scene['target'])}
up = {v(scene['up'])}
fov = {scene['vfov_deg']}
[image]
width = {scene['width']}
height = {scene['height']}
spp = 1
[materials.white]
ka = [1, 1, 1]
kd = [0.7, 0.7, 0.7]
ks = [0.3, 0.3, 0.3]
ns = 40
specular = "phong"
[[objects]]
mesh = "{os.path.abspath(mesh)}"
shading = "flat"
material = "white"
[[lights]]
type = "point"
position = {v(scene['light'])}
color = [1, 1, 1]
""")


def timed(cmd):
    """Wall seconds of one process."""
    t = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t


def main():
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("meshes", nargs="*", default=[os.path.join(SHARED, "data", m) for m in MESHES])
    p.add_argument("--rounds", type=int, default=3)
    a = p.parse_args()
    work = tempfile.mkdtemp(prefix="penumbra-whole-")
    rows = []
    for mesh in a.meshes:
        name = os.path.basename(mesh).split(".")[0]
        times = {}
        for r in range(a.rounds):
            for t in (1, 2):
                pov, scene = povray(mesh, t, work)
                toml = os.path.join(work, f"{name}.toml")
                penumbra_scene(mesh, scene, toml)
                png = os.path.join(work, f"{name}.png")
                fresh = os.path.join(work, f"fresh-{name}")
                warm = os.path.join(work, f"warm-{name}")
                base = [PENUMBRA, "render", toml, "-q", "-o", png, "--threads", str(t)]
                if r == 0:
                    timed(base + ["--cache", warm])  # fills the warm cache, untimed
                variants = [("no cache", ["--no-cache"]), ("writing the cache", ["--cache", fresh]),
                            ("from the cache", ["--cache", warm])]
                runs = {"POV-Ray": pov}
                # In turn, a different one first each round: the first after POV-Ray ran slower.
                for k, flags in variants[r % 3:] + variants[:r % 3]:
                    shutil.rmtree(fresh, ignore_errors=True)
                    runs[k] = timed(base + flags)
                for k, s in runs.items():
                    times.setdefault((t, k), []).append(s)
                print(json.dumps({"mesh": name, "round": r, "threads": t, **runs}), flush=True)
        for t in (1, 2):
            pov = times[(t, "POV-Ray")]
            for k in ("no cache", "writing the cache", "from the cache"):
                ours = times[(t, k)]
                ratio = statistics.median(o / q for o, q in zip(ours, pov))
                rows.append(f"| {name} | {t} | {k} | {statistics.median(ours):.3f} | "
                            f"{statistics.median(pov):.3f} | {ratio:.3f}× |")
    print("\n| mesh | threads | penumbra | penumbra (s) | POV-Ray (s) | penumbra / POV-Ray |")
    print("|---|---|---|---|---|---|")
    print("\n".join(rows))
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
