#!/usr/bin/env python3
"""Turn the raw outputs of the PERF.md measurements (in a results folder)
into the Markdown tables of PERF.md. Usage: scripts/perf_tables.py DIR
(see scripts/perf.sh for what DIR holds). Prints the tables by name."""
import json, re, statistics, sys, os

d = sys.argv[1]

def kernels():
    rows = {}
    for line in open(os.path.join(d, "kernels.txt")):
        m = re.match(r"test kernel/(\w+)/(\w+) \.\.\. bench:\s+(\d+) ns/iter", line)
        if m:
            rows.setdefault(m[1], {})[m[2]] = int(m[3])
    out = []
    for k, v in rows.items():
        s, x = v["scalar"], v["x8"]
        out.append(f"| {k} | {s:,} | {x:,} | {4096 / s * 1e3:.0f} | {4096 / x * 1e3:.0f} | {s / x:.1f}× |")
    return "\n".join(out)

def traversal():
    rows = {}
    for line in open(os.path.join(d, "traversal.txt")):
        m = re.match(r"test traversal/(\w+)/(\w+)/(\w+)/([\w-]+) \.\.\. bench:\s+(\d+) ns/iter", line)
        if m:
            rows.setdefault(f"{m[1]} / {m[2]}", {})[f"{m[3]}/{m[4]}"] = int(m[5])
    out = []
    for k, v in rows.items():
        c1, c8, cw = v["closest/single-ray"], v["closest/packet8"], v["closest/wide-single-ray"]
        a1, a8, aw = v["any/single-ray"], v["any/packet8"], v["any/wide-single-ray"]
        out.append(f"| {k} | {c1:,} | {c8:,} | {c1 / c8:.2f}× | {cw:,} | {c1 / cw:.2f}× | "
                   f"{a1:,} | {a8:,} | {a1 / a8:.2f}× | {aw:,} | {a1 / aw:.2f}× |")
    return "\n".join(out)

MODE_SCENES = ["balls_s2", "balls_s3", "balls_s4", "balls_s5", "gears_s4", "mount_s6", "rings_s7",
               "teapot_s12", "tetra_s6", "tree_s11", "bunny", "dragon"]

def modes():
    out = []
    for s in MODE_SCENES:
        secs, nodes, auto = {}, 0, ""
        for m in ["packet", "ray", "auto"]:
            x = json.load(open(os.path.join(d, f"mode_{s}_{m}.json")))["results"][0]
            secs[m] = x["seconds"]["render"]
            nodes = x["bvh"]["nodes"]
            if m == "auto":
                auto = x["wavefront"]["traversal"]["secondary"]
        best = min(("packet", "ray"), key=lambda m: secs[m])
        out.append(f"| {s} | {nodes:,} | {secs['packet']:.3f} | {secs['ray']:.3f} | {secs['packet'] / secs['ray']:.2f}× | "
                   f"{secs['auto']:.3f} ({auto}) | {best} |")
    return "\n".join(out)

def bench_pair(path):
    res = json.load(open(path))["results"]
    r = [x for x in res if x["engine"] == "recursive"][0]
    w = [x for x in res if x["engine"] == "wavefront"][0]
    return r, w

def spd(threads):
    out, ratios = [], []
    for s in ["balls_s4", "gears_s4", "mount_s6", "rings_s7", "teapot_s12", "tetra_s6", "tree_s11"]:
        r, w = bench_pair(os.path.join(d, f"{s}_{threads}t.json"))
        R = w["rays"]
        ratio = r["seconds"]["render"] / w["seconds"]["render"]
        ratios.append(ratio)
        out.append(f"| {s} | {R['primary']:,} / {R['shadow']:,} / {R['reflection']:,} / {R['refraction']:,} | "
                   f"{r['seconds']['render']:.3f} | {w['seconds']['render']:.3f} | {r['mrays_per_second']:.2f} | "
                   f"{w['mrays_per_second']:.2f} | {ratio:.2f}× |")
    return "\n".join(out), statistics.median(ratios)

def spd_kinds():
    out = []
    for s in ["balls_s4", "gears_s4", "mount_s6", "rings_s7", "teapot_s12", "tetra_s6", "tree_s11"]:
        _, w = bench_pair(os.path.join(d, f"{s}_1t.json"))
        k = w["wavefront"]["kernel_mrays_per_second"]
        o = {q: w["wavefront"][q]["traversal_lane_occupancy"] for q in ["primary", "reflection", "refraction", "shadow"]}
        f = lambda v: f"{v:.1f}" if v > 0 else "–"
        g = lambda v: f"{v * 100:.0f}%" if v > 0 else "–"
        out.append(f"| {s} | {f(k['primary'])} | {f(k['reflection'])} | {f(k['refraction'])} | {f(k['shadow'])} | "
                   f"{g(o['primary'])} / {g(o['reflection'])} / {g(o['refraction'])} / {g(o['shadow'])} |")
    return "\n".join(out)

def threads():
    out = []
    for s in ["balls_s4", "gears_s4", "mount_s6", "rings_s7", "teapot_s12", "tetra_s6", "tree_s11"]:
        r1, w1 = bench_pair(os.path.join(d, f"{s}_1t.json"))
        r2, w2 = bench_pair(os.path.join(d, f"{s}_2t.json"))
        out.append(f"| {s} | {r1['seconds']['render']:.3f} | {r2['seconds']['render']:.3f} | "
                   f"{r1['seconds']['render'] / r2['seconds']['render']:.2f}× | {w1['seconds']['render']:.3f} | "
                   f"{w2['seconds']['render']:.3f} | {w1['seconds']['render'] / w2['seconds']['render']:.2f}× |")
    return "\n".join(out)

def brute():
    out = []
    for s in ["spheres_mirror.toml", "half_mirror_and_glass.toml", "balls_s2.nff"]:
        r, w = bench_pair(os.path.join(d, f"brute_{s}.json"))
        out.append(f"| {s} | {r['rays']['total']:,} | {r['seconds']['render']:.3f} | {w['seconds']['render']:.3f} | "
                   f"{r['mrays_per_second']:.2f} | {w['mrays_per_second']:.2f} | {r['seconds']['render'] / w['seconds']['render']:.2f}× |")
    return "\n".join(out)

print("== KERNEL_TABLE"); print(kernels())
print("== TRAVERSAL_TABLE"); print(traversal())
print("== BRUTE_TABLE"); print(brute())
t, m = spd(1)
print("== SPD_TABLE"); print(t); print("== SPD_MEDIAN"); print(f"{m:.2f}×")
print("== SPD_KIND_TABLE"); print(spd_kinds())
print("== THREAD_TABLE"); print(threads())
print("== MODES_TABLE"); print(modes())
