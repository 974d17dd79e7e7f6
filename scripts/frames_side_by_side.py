#!/usr/bin/env python3
"""Whole frames of several wavetrace binaries side by side (PERF.md §13, §14).

Each run renders every scene once with every binary and engine in turn
(interleaved, so the machine's drift touches all alike), at 513x513, depth 5,
one thread, and reads `seconds.render` from the statistics JSON. Prints the
median and the minimum over the runs per (scene, binary, engine) and writes
all times to OUT.json.

    scripts/frames_side_by_side.py old=/path/to/old,new=target/release/wavetrace \
        wavefront,recursive 5 balls_s4,gears_s4 OUT.json
"""
import json, os, statistics as st, subprocess, sys, tempfile

bins = dict(x.split('=', 1) for x in sys.argv[1].split(','))
engines = sys.argv[2].split(',')
runs = int(sys.argv[3])
scenes = sys.argv[4].split(',')
out = sys.argv[5]
data = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'data', 'spd')
tmp = tempfile.mkdtemp()
res = {}
for r in range(runs):
    for s in scenes:
        for b, path in bins.items():
            for e in engines:
                stats = os.path.join(tmp, 'stats.json')
                subprocess.run([path, 'render', os.path.join(data, f'{s}.nff'), '--width', '513', '--height', '513',
                                '--threads', '1', '--engine', e, '-o', os.path.join(tmp, 'f.pfm'), '--stats', stats,
                                '--quiet'], check=True)
                res.setdefault((s, b, e), []).append(json.load(open(stats))['seconds']['render'])
    print('run', r, 'done', flush=True)
json.dump({'|'.join(k): v for k, v in res.items()}, open(out, 'w'))
for label, f in (('median', st.median), ('min', min)):
    print(label + ':')
    for s in scenes:
        print(s, ' '.join(f"{b}/{e}={f(res[(s, b, e)]):.4f}" for b in bins for e in engines))
