#!/usr/bin/env python3
"""Render time on 1 and 2 threads, interleaved (PERF.md §13, §14, §22).

    scripts/thread_scaling.py target/release/wavetrace 7 balls_s4,tetra_s6 OUT.json
    scripts/thread_scaling.py old=/path/to/old,new=target/release/wavetrace 7 balls_s4 OUT.json

Each run renders every scene at 513x513 with every binary in turn, with
--threads 1 then 2, and reads `seconds.render`; prints per binary the
ratio of medians and the ratio of minima.
"""
import json, os, statistics as st, subprocess, sys, tempfile

arg, runs, scenes, out = sys.argv[1], int(sys.argv[2]), sys.argv[3].split(','), sys.argv[4]
bins = dict(x.split('=', 1) for x in arg.split(',')) if '=' in arg else {'': arg}
data = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'data', 'spd')
tmp = tempfile.mkdtemp()
res = {}
for r in range(runs):
    for s in scenes:
        for b, path in bins.items():
            for t in ('1', '2'):
                stats = os.path.join(tmp, 'stats.json')
                subprocess.run([path, 'render', os.path.join(data, f'{s}.nff'), '--width', '513', '--height', '513',
                                '--threads', t, '-o', os.path.join(tmp, 'f.pfm'), '--stats', stats, '--quiet'],
                               check=True)
                res.setdefault((s, b, t), []).append(json.load(open(stats))['seconds']['render'])
json.dump({'|'.join(k for k in key if k): v for key, v in res.items()}, open(out, 'w'))
for s in scenes:
    for b in bins:
        m1, m2 = st.median(res[(s, b, '1')]), st.median(res[(s, b, '2')])
        n1, n2 = min(res[(s, b, '1')]), min(res[(s, b, '2')])
        label = f"{s} {b}".strip()
        print(f"{label:18} 1t {m1:.4f} 2t {m2:.4f} median-ratio {m1 / m2:.3f}  min-ratio {n1 / n2:.3f}")
