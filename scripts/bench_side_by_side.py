#!/usr/bin/env python3
"""Whole frames by `wavetrace bench`, several binaries side by side (PERF.md §24).

The issues define a frame's time by `wavetrace bench SCENE --width 513
--height 513 --threads 1 --runs 5`: one warm-up render, then five timed
ones in one process, reported as their median. This runs that command for
every binary in turn, scene by scene, `rounds` times (interleaved, so the
machine's drift touches all alike), and prints per scene and binary the
median over the rounds of bench's medians, and each binary's ratio to the
first one named. (`scripts/frames_side_by_side.py` times one cold render
per process instead: first touches of memory included.)

    scripts/bench_side_by_side.py old=/path/to/old,new=target/release/wavetrace \
        wavefront 5 balls_s4,gears_s4 OUT.json
"""
import json, os, statistics as st, subprocess, sys, tempfile

bins = dict(x.split('=', 1) for x in sys.argv[1].split(','))
engine, rounds, scenes, out = sys.argv[2], int(sys.argv[3]), sys.argv[4].split(','), sys.argv[5]
data = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'data', 'spd')
tmp = tempfile.mkdtemp()
res = {}
for r in range(rounds):
    for s in scenes:
        for b, path in bins.items():
            js = os.path.join(tmp, 'bench.json')
            subprocess.run([path, 'bench', os.path.join(data, f'{s}.nff'), '--width', '513', '--height', '513',
                            '--threads', '1', '--runs', '5', '--engines', engine, '--json', js, '--quiet'],
                           check=True, stdout=subprocess.DEVNULL)
            rows = [x for x in json.load(open(js))['results'] if x.get('engine') == engine]
            res.setdefault((s, b), []).append(rows[0]['seconds']['render'])
    print('round', r, 'done', flush=True)
json.dump({'|'.join(k): v for k, v in res.items()}, open(out, 'w'))
first = next(iter(bins))
ratios = {b: [] for b in bins}
for s in scenes:
    m = {b: st.median(res[(s, b)]) for b in bins}
    for b in bins:
        ratios[b].append(m[first] / m[b])
    print(f"{s:11}", ' '.join(f"{b} {m[b]:.4f} ({m[first] / m[b]:.2f}x)" for b in bins))
print('median of the per-scene ratios to', first + ':', ' '.join(f"{b} {st.median(v):.2f}" for b, v in ratios.items()))
