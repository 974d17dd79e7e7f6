#!/usr/bin/env python3
"""Render time on 1 and 2 threads, interleaved (PERF.md §13, §14).

    scripts/thread_scaling.py target/release/wavetrace 7 balls_s4,tetra_s6 OUT.json

Each run renders every scene at 513x513 with --threads 1 then 2 and reads
`seconds.render`; prints the ratio of medians and the ratio of minima.
"""
import json, os, statistics as st, subprocess, sys, tempfile

b, runs, scenes, out = sys.argv[1], int(sys.argv[2]), sys.argv[3].split(','), sys.argv[4]
data = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'data', 'spd')
tmp = tempfile.mkdtemp()
res = {}
for r in range(runs):
    for s in scenes:
        for t in ('1', '2'):
            stats = os.path.join(tmp, 'stats.json')
            subprocess.run([b, 'render', os.path.join(data, f'{s}.nff'), '--width', '513', '--height', '513',
                            '--threads', t, '-o', os.path.join(tmp, 'f.pfm'), '--stats', stats, '--quiet'], check=True)
            res.setdefault((s, t), []).append(json.load(open(stats))['seconds']['render'])
json.dump({f'{k[0]}|{k[1]}': v for k, v in res.items()}, open(out, 'w'))
for s in scenes:
    m1, m2 = st.median(res[(s, '1')]), st.median(res[(s, '2')])
    n1, n2 = min(res[(s, '1')]), min(res[(s, '2')])
    print(f"{s:11} 1t {m1:.4f} 2t {m2:.4f} median-ratio {m1 / m2:.3f}  min-ratio {n1 / n2:.3f}")
