#!/usr/bin/env python3
"""Render time on 1 and 2 threads, interleaved (PERF.md §13, §14, §22, §24).

    scripts/thread_scaling.py target/release/wavetrace 7 balls_s4,tetra_s6 OUT.json
    scripts/thread_scaling.py old=/path/to/old,new=target/release/wavetrace 7 balls_s4 OUT.json

Each run renders every scene at 513x513 with every binary in turn, with
--threads 1 then 2, and reads `seconds.render`; prints per binary the
ratio of medians and the ratio of minima.

With --pair (Linux, at least two CPUs allowed), each run also renders the
scene on one thread twice at once, pinned to two different CPUs, as two
processes that share nothing but the machine. `pair` is then
2 x (one process alone) / (each of the pair): the scaling two independent
single-thread frames get on these CPUs, the ceiling for a 2-thread frame
(below 2 where the two CPUs slow each other: shared cores, caches,
memory, clock, or a host that runs other guests on them).
"""
import json, os, statistics as st, subprocess, sys, tempfile

args = [a for a in sys.argv[1:] if a != '--pair']
pair = '--pair' in sys.argv[1:]
arg, runs, scenes, out = args[0], int(args[1]), args[2].split(','), args[3]
bins = dict(x.split('=', 1) for x in arg.split(',')) if '=' in arg else {'': arg}
data = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'data', 'spd')
tmp = tempfile.mkdtemp()
cpus = sorted(os.sched_getaffinity(0))[:2] if hasattr(os, 'sched_getaffinity') else []
if pair and len(cpus) < 2:
    sys.exit('--pair needs two CPUs this process may run on')


def command(path, scene, threads, tag, cpu=None):
    stats = os.path.join(tmp, f'stats{tag}.json')
    cmd = [path, 'render', os.path.join(data, f'{scene}.nff'), '--width', '513', '--height', '513',
           '--threads', str(threads), '-o', os.path.join(tmp, f'f{tag}.pfm'), '--stats', stats, '--quiet']
    return (['taskset', '-c', str(cpu)] + cmd if cpu is not None else cmd), stats


def seconds(stats):
    return json.load(open(stats))['seconds']['render']


res = {}
for r in range(runs):
    for s in scenes:
        for b, path in bins.items():
            for t in ('1', '2'):
                cmd, stats = command(path, s, t, '')
                subprocess.run(cmd, check=True)
                res.setdefault((s, b, t), []).append(seconds(stats))
            if pair:
                cmd, stats = command(path, s, 1, 'a', cpus[0])
                subprocess.run(cmd, check=True)
                alone = seconds(stats)
                procs = [command(path, s, 1, f'p{k}', cpus[k]) for k in range(2)]
                running = [subprocess.Popen(c) for c, _ in procs]
                if any(p.wait() for p in running):
                    sys.exit(f'{s}: a paired render failed')
                both = [seconds(st_) for _, st_ in procs]
                res.setdefault((s, b, 'alone'), []).append(alone)
                res.setdefault((s, b, 'pair'), []).append(sum(both) / 2)
json.dump({'|'.join(k for k in key if k): v for key, v in res.items()}, open(out, 'w'))
for s in scenes:
    for b in bins:
        m1, m2 = st.median(res[(s, b, '1')]), st.median(res[(s, b, '2')])
        n1, n2 = min(res[(s, b, '1')]), min(res[(s, b, '2')])
        label = f"{s} {b}".strip()
        line = f"{label:18} 1t {m1:.4f} 2t {m2:.4f} median-ratio {m1 / m2:.3f}  min-ratio {n1 / n2:.3f}"
        if pair:
            a, p = st.median(res[(s, b, 'alone')]), st.median(res[(s, b, 'pair')])
            line += f"  pair {2 * a / p:.3f} (alone {a:.4f}, each of two {p:.4f})"
        print(line)
