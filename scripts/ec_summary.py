#!/usr/bin/env python3
"""Per-scene medians of embree-compare's ratios over several processes
(PERF.md §22): each JSON is one `embree-compare ... --json FILE` run.

    for i in 1 2 3 4 5; do target/release/embree-compare SCENES --runs 3 --min-run-ms 60 --json ec_$i.json; done
    scripts/ec_summary.py ec_*.json

Prints, for the ratios the issue targets, each scene's median over the
files, then the median and the least over the scenes.
"""
import json,statistics as st,sys
files=sys.argv[1:]
allr={}
for f in files:
    d=json.load(open(f))
    for sect in ('rows','shadow_rows'):
        for r in d[sect]:
            for rk,v in r.items():
                if rk.startswith('ratio'): allr.setdefault((sect[:3]+'/'+r['kind'],rk),{}).setdefault(r.get('scene'),[]).append(v)
want=['ratio_wavetrace64_over_embree8','ratio_wavetrace64_over_embree16','ratio_wavetrace_wide1_over_embree1','ratio_occluded1_cached_over_embree','ratio_occluded64_over_embree_occluded8']
for (k,rk),sc in sorted(allr.items()):
    if rk not in want: continue
    meds={s:st.median(v) for s,v in sc.items()}
    print(k.ljust(14),rk.replace('ratio_','').ljust(36),' '.join('%s %.3f'%(s[:6],m) for s,m in meds.items()),' | median %.3f min %.3f'%(st.median(meds.values()),min(meds.values())))
