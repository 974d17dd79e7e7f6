#!/usr/bin/env python3
"""Ctrl-C latency of `wavetrace render`: start a long render, send SIGINT
after 1 s, time until the process exits (status 130). Prints each run and
the median. Usage: scripts/ctrlc_latency.py [RUNS] [ENGINE]"""
import signal, statistics, subprocess, sys, time

runs = int(sys.argv[1]) if len(sys.argv) > 1 else 5
engine = sys.argv[2] if len(sys.argv) > 2 else "wavefront"
lat = []
for i in range(runs):
    p = subprocess.Popen(["target/release/wavetrace", "render", "scenes/whitted1980.toml", "-o", "/tmp/ctrlc.png",
                          "--width", "4000", "--height", "4000", "--spp", "16", "--quiet", "--engine", engine],
                         stderr=subprocess.PIPE)
    time.sleep(1.0)
    t0 = time.monotonic()
    p.send_signal(signal.SIGINT)
    p.wait()
    dt = time.monotonic() - t0
    assert p.returncode == 130, p.returncode
    lat.append(dt)
    print(f"run {i}: {dt * 1000:.1f} ms, exit {p.returncode}")
print(f"median {statistics.median(lat) * 1000:.1f} ms, max {max(lat) * 1000:.1f} ms over {runs} runs ({engine})")
