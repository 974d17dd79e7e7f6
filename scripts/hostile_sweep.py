#!/usr/bin/env python3
"""Hostile-input sweep (issue 11): runs the wavetrace binary on every hostile
case, each under a memory limit (address space, and a peak-RSS bound read
with wait4) and a time limit, and asserts the exit status, the message, and
that no file is left behind but the ones the case expects.

    python3 scripts/hostile_sweep.py [--bin target/release/wavetrace] [-k NAME]

Exit status 0 when every case passes; 1 otherwise (each failure is printed).
`.ci/run` runs it after the tests. A case is one entry of CASES: add new
ones there.
"""

import argparse
import os
import resource
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# Address space of every run: 4 GiB, plus 256 MiB per core (each worker thread
# may reserve a 64 MiB malloc arena and its stack).
AS_LIMIT = (4 << 30) + (os.cpu_count() or 1) * (256 << 20)
TIME_LIMIT = 60.0  # seconds for every run

SPHERE_TOML = """[camera]
from = [0.0, 0.0, 5.0]
at = [0.0, 0.0, 0.0]
fov = 40.0
width = 32
height = 32

[[light]]
position = [2.0, 3.0, 4.0]
intensity = 20.0

[materials.white]
kd = [0.8, 0.8, 0.8]

[[object]]
type = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "white"
"""

NFF_HEAD = "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 40\nresolution 16 16\nl 2 3 4\nf 0.8 0.8 0.8 1 0 0 0 1\n"


class Case:
    """One hostile run: `setup(dir, bin)` makes the inputs; `args` may use
    {d} (the case's directory); `during(proc, dir)` may signal the process."""

    def __init__(self, name, args, code, message, left=(), setup=None, during=None, max_rss_mib=1024,
                 stdout=None):
        self.name, self.args, self.code, self.message = name, args, code, message
        self.left, self.setup, self.during = set(left), setup, during
        self.max_rss_mib, self.stdout = max_rss_mib, stdout


def write(d, name, text):
    (d / name).write_text(text)


def sphere(d, b, extra="", name="s.toml"):
    write(d, name, SPHERE_TOML + "\n" + extra)


def mkfifo(d, name):
    os.mkfifo(d / name)


def exr_bomb(d, b):
    # A small ZIP-compressed EXR that declares 2400x2400 texels (66 MiB).
    write(d, "gen.toml", '[camera]\nfrom = [0.0, 0.0, 5.0]\nat = [0.0, 0.0, 0.0]\nfov = 40.0\n\n'
                         '[background]\ncolor = [0.2, 0.3, 0.4]\n')
    subprocess.run([b, "render", str(d / "gen.toml"), "-o", str(d / "bomb.exr"), "--width", "2400", "--height",
                    "2400", "--quiet"], check=True)
    (d / "gen.toml").unlink()
    sphere(d, b, '[background]\nenvmap = "bomb.exr"\n')


def many_lights(d, b):
    # 65,530 lights in all: 64 B x (6 + 65,530) x 4096^2 x 65,536 x 4 threads wraps to 0.
    lights = "".join(f"l {i * 1e-3} 5 5\n" for i in range(1, 65530))
    write(d, "lights.nff", NFF_HEAD + lights + "s 0 0 0 1\n")


def big_nff(d, b):
    with open(d / "big.nff", "w") as f:
        f.write(NFF_HEAD)
        f.writelines(f"s {i % 100} {(i // 100) % 100} -{i // 10000} 0.3\n" for i in range(1_500_000))


def mesh(d, b, obj, mtl=None, extra='material = "white"\n'):
    write(d, "m.obj", obj)
    if mtl is not None:
        write(d, "m.mtl", mtl)
    sphere(d, b, f'[[object]]\ntype = "mesh"\nfile = "m.obj"\n{extra}')


PLY_HEAD = ("ply\nformat {fmt} 1.0\nelement vertex {nv}\nproperty float x\nproperty float y\nproperty float z\n"
            "element face {nf}\nproperty list uchar int vertex_indices\nend_header\n")


def ply_mesh(d, b, name, data):
    (d / name).write_bytes(data)
    sphere(d, b, f'[[object]]\ntype = "mesh"\nfile = "{name}"\nmaterial = "white"\n')


def ply_bomb(d, b):
    # 128 MiB of ASCII zeros after a valid header, gzipped to about 130 KiB:
    # refused once it passes 128 times its size, not decompressed to the end.
    import gzip
    with gzip.open(d / "m.ply.gz", "wb", compresslevel=9) as f:
        f.write(PLY_HEAD.format(fmt="ascii", nv=3, nf=1).encode())
        zeros = b"0" * (1 << 20)
        for _ in range(128):
            f.write(zeros)
    sphere(d, b, '[[object]]\ntype = "mesh"\nfile = "m.ply.gz"\nmaterial = "white"\n')


def toml_with(replace_from, replace_to):
    return lambda d, b: write(d, "s.toml", SPHERE_TOML.replace(replace_from, replace_to))


def wait_for(cond, proc, limit=30.0):
    t0 = time.time()
    while not cond():
        if proc.poll() is not None or time.time() - t0 > limit:
            return False
        time.sleep(0.005)
    return True


def signal_after(sig, seconds):
    def during(proc, d):
        time.sleep(seconds)
        proc.send_signal(sig)
    return during


def signal_when_temp(sig):
    def during(proc, d):
        # A write's temporary file, not the writability probe (.check.tmp).
        tmp = lambda: any(p.name.endswith(".tmp") and not p.name.endswith(".check.tmp") for p in d.iterdir())
        if wait_for(tmp, proc):
            proc.send_signal(sig)
    return during


def signal_when_exists(sig, name):
    def during(proc, d):
        if wait_for(lambda: (d / name).exists(), proc):
            proc.send_signal(sig)
    return during


R = ["render", "{d}/s.toml", "--quiet"]
BIG = ["--width", "2000", "--height", "2000", "--spp", "64", "--threads", "1"]

CASES = [
    # 2. EXR decompression bomb
    Case("exr-bomb", R + ["-o", "{d}/o.png", "--max-memory", "20"], 2, "declares 2400x2400",
         left={"s.toml", "bomb.exr"}, setup=exr_bomb, max_rss_mib=40),
    # 3. the estimate overflows
    Case("max-memory-huge", R + ["-o", "{d}/o.png", "--max-memory", "17592186044416"], 0, "",
         left={"s.toml", "o.png"}, setup=sphere),
    # (bounded queues make this render small, so a limit just below its estimate must refuse it)
    Case("estimate-wraps-4-threads", ["render", "{d}/lights.nff", "-o", "{d}/o.png", "--width", "2", "--height", "2",
                                      "--tile", "4096", "--spp", "65536", "--threads", "4", "--max-memory", "17",
                                      "--quiet"], 2,
         "needs about", left={"lights.nff"}, setup=many_lights, max_rss_mib=200),
    # 4. --trace memory
    Case("trace-tiny-tiles", R + ["-o", "{d}/o.png", "--width", "512", "--height", "512", "--tile", "1",
                                  "--max-memory", "50", "--trace", "{d}/t.json"], 2, "needs about",
         left={"s.toml"}, setup=sphere, max_rss_mib=50),
    # 5. output encoding
    Case("pfm-encoding", R + ["-o", "{d}/o.pfm", "--width", "2048", "--height", "2048", "--max-memory", "60"], 2,
         "needs about", left={"s.toml"}, setup=sphere, max_rss_mib=60),
    Case("png-encoding-fits", R + ["-o", "{d}/o.png", "--width", "2048", "--height", "2048", "--max-memory", "95"],
         0, "", left={"s.toml", "o.png"}, setup=sphere, max_rss_mib=95),
    # 6. the scene file
    Case("scene-dev-zero", ["info", "{d}/zero.nff"], 2, "not a regular file", left={"zero.nff"},
         setup=lambda d, b: os.symlink("/dev/zero", d / "zero.nff"), max_rss_mib=100),
    Case("scene-fifo", ["info", "{d}/f.toml"], 2, "not a regular file", left={"f.toml"},
         setup=lambda d, b: mkfifo(d, "f.toml")),
    Case("sigint-while-loading", ["info", "{d}/big.nff"], 130, "interrupted", left={"big.nff"}, setup=big_nff,
         during=signal_after(signal.SIGINT, 0.1)),
    # 7. clobbered files
    Case("stats-onto-scene", R + ["-o", "{d}/o.png", "--stats", "{d}/s.toml"], 2, "input", left={"s.toml"},
         setup=sphere),
    Case("stats-onto-image", R + ["-o", "{d}/o.png", "--stats", "{d}/o.png"], 2, "same file", left={"s.toml"},
         setup=sphere),
    Case("trace-via-symlink-onto-scene", R + ["-o", "{d}/o.png", "--trace", "{d}/l.json"], 2, "input",
         left={"s.toml", "l.json"}, setup=lambda d, b: (sphere(d, b), os.symlink(d / "s.toml", d / "l.json"))),
    Case("stats-onto-mesh", R + ["-o", "{d}/o.png", "--stats", "{d}/m.obj"], 2, "input",
         left={"s.toml", "m.obj"}, setup=lambda d, b: mesh(d, b, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")),
    Case("stats-no-dir", R + ["-o", "{d}/o.png", "--stats", "{d}/nodir/s.json"], 2, "nodir", left={"s.toml"},
         setup=sphere),
    # 8. signals at every stage, non-regular outputs
    Case("sigterm-during-write", R + ["-o", "{d}/o.exr", "--width", "3000", "--height", "3000"], 143,
         "interrupted", left={"s.toml"}, setup=sphere, during=signal_when_temp(signal.SIGTERM)),
    Case("sigint-during-aov", R + ["-o", "{d}/o.png", "--width", "1200", "--height", "1200", "--spp", "8", "--aov",
                                   "depth"], 130, "interrupted", left={"s.toml"}, setup=sphere,
         during=signal_when_exists(signal.SIGINT, "o.png")),
    Case("sigterm-during-render", R + ["-o", "{d}/o.pfm"] + BIG, 143, "interrupted", left={"s.toml"},
         setup=sphere, during=signal_after(signal.SIGTERM, 0.7)),
    Case("fifo-output", R + ["-o", "{d}/f.png"], 2, "not a regular file", left={"s.toml", "f.png"},
         setup=lambda d, b: (sphere(d, b), mkfifo(d, "f.png"))),
    # 9. TOML vectors
    Case("toml-vector-of-4", ["info", "{d}/s.toml"], 2, "s.toml:17: expected exactly 3 numbers, found 4",
         left={"s.toml"}, setup=toml_with("center = [0.0, 0.0, 0.0]", "center = [1, 2, 3, 4]")),
    Case("toml-vector-junk", ["info", "{d}/s.toml"], 2, "s.toml:3:", left={"s.toml"},
         setup=toml_with("at = [0.0, 0.0, 0.0]", 'at = [0, 0, 0, "junk", true]')),
    # 10. MTL validation
    Case("mtl-ks-5", ["info", "{d}/s.toml"], 2, "m.mtl:1:", left={"s.toml", "m.obj", "m.mtl"},
         setup=lambda d, b: mesh(d, b, "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl hot\nf 1 2 3\n",
                                 "newmtl hot\nKs 5 5 5\nillum 3\n", extra="")),
    # 11. OBJ
    Case("obj-some-vertex-colours", ["info", "{d}/s.toml"], 0, "", left={"s.toml", "m.obj"},
         setup=lambda d, b: mesh(d, b, "v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), stdout="triangle"),
    Case("obj-tiny-w", ["info", "{d}/s.toml"], 0, "", left={"s.toml", "m.obj"},
         setup=lambda d, b: mesh(d, b, "v 1 1 1 1e-45\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), stdout="triangle"),
    Case("obj-overflow-names-line", ["info", "{d}/s.toml"], 2, "m.obj:2:", left={"s.toml", "m.obj"},
         setup=lambda d, b: mesh(d, b, "v 0 0 0\nv 1e10 0 0\nv 0 1 0\nf 1 2 3\n",
                                 extra='material = "white"\nscale = 1e30\n')),
    # 11b. PLY: counts that would allocate terabytes, a gzip bomb, a cut binary file
    Case("ply-huge-vertex-count", ["info", "{d}/s.toml"], 2, "m.ply:3: element 'vertex' declares",
         left={"s.toml", "m.ply"}, max_rss_mib=64,
         setup=lambda d, b: ply_mesh(d, b, "m.ply", (PLY_HEAD.format(fmt="binary_little_endian", nv=1 << 60, nf=1)
                                                      + "x" * 64).encode())),
    Case("ply-huge-face-list", ["info", "{d}/s.toml"], 2, "m.ply: byte offset", left={"s.toml", "m.ply"},
         max_rss_mib=64,
         setup=lambda d, b: ply_mesh(d, b, "m.ply", PLY_HEAD.format(fmt="binary_little_endian", nv=3, nf=1)
                                     .replace("uchar int", "uint int").encode() + bytes(36) + b"\xff\xff\xff\xff")),
    Case("ply-gzip-bomb", ["info", "{d}/s.toml"], 2, "refused as a gzip bomb", left={"s.toml", "m.ply.gz"},
         max_rss_mib=256, setup=ply_bomb),
    # 12. the smaller ones
    Case("nff-bom", ["info", "{d}/b.nff"], 0, "", left={"b.nff"},
         setup=lambda d, b: write(d, "b.nff", "\ufeff" + NFF_HEAD + "s 0 0 0 1\n"), stdout="sphere"),
    Case("long-token", ["info", "{d}/t.nff"], 2, "(1048576 bytes)", left={"t.nff"},
         setup=lambda d, b: write(d, "t.nff", NFF_HEAD + "x" * (1 << 20) + "\n")),
    Case("nul-token", ["info", "{d}/t.nff"], 2, "\\u{0}", left={"t.nff"},
         setup=lambda d, b: write(d, "t.nff", NFF_HEAD + "s\0 0 0 0 1\n")),
    Case("threads-out-of-range", R + ["-o", "{d}/o.png", "--threads", "2000"], 2, "0 for all cores",
         left={"s.toml"}, setup=sphere),
    Case("small-crop-large-tile", R + ["-o", "{d}/o.pfm", "--width", "4096", "--height", "4096", "--crop",
                                       "0,0,8,8", "--tile", "4096", "--spp", "16", "--max-memory", "300"], 0, "",
         left={"s.toml", "o.pfm", "o.pfm.json"}, setup=sphere, max_rss_mib=300),  # o.pfm.json: the crop record
    Case("save-partial-onto-dir", R + ["-o", "{d}/o.png", "--save-partial"] + BIG, 130, "o.partial.png",
         left={"s.toml", "o.partial.png"}, setup=lambda d, b: (sphere(d, b), (d / "o.partial.png").mkdir()),
         during=signal_after(signal.SIGINT, 0.7)),
    # 13. non-finite pixels
    Case("nan-warning", R + ["-o", "{d}/o.pfm"], 0, "warning: 124 pixels are not finite", left={"s.toml", "o.pfm"},
         setup=lambda d, b: sphere(d, b, "[[light]]\nposition = [0.0, 0.0, 1.5]\ncolor = [3e38, 3e38, 3e38]\n")),
]


def limit_child():
    resource.setrlimit(resource.RLIMIT_AS, (AS_LIMIT, AS_LIMIT))


def run_case(case, binary):
    """Returns a list of failures (empty: passed)."""
    with tempfile.TemporaryDirectory(prefix=f"sweep-{case.name}-") as tmp:
        d = Path(tmp)
        if case.setup:
            case.setup(d, binary)
        args = [binary] + [a.format(d=d) for a in case.args]
        proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=limit_child)
        out_err = {}

        def drain(stream, key):
            out_err[key] = stream.read()

        import threading
        readers = [threading.Thread(target=drain, args=(proc.stdout, "out")),
                   threading.Thread(target=drain, args=(proc.stderr, "err"))]
        for t in readers:
            t.start()
        timer = threading.Timer(TIME_LIMIT, lambda: proc.kill())
        timer.start()
        if case.during:
            case.during(proc, d)
        _, status, usage = os.wait4(proc.pid, 0)
        timer.cancel()
        proc.returncode = os.waitstatus_to_exitcode(status)
        for t in readers:
            t.join()
        err = out_err.get("err", b"").decode("utf-8", "replace")
        out = out_err.get("out", b"").decode("utf-8", "replace")
        rss_mib = usage.ru_maxrss / 1024
        fails = []
        if proc.returncode != case.code:
            fails.append(f"exit {proc.returncode}, expected {case.code}")
        if case.message and case.message not in err:
            fails.append(f"stderr lacks {case.message!r}")
        if case.code == 2:
            lines = err.strip().splitlines()
            if len(lines) != 1 or not lines[0].startswith("error:"):
                fails.append("not one 'error:' line")
        if "internal error" in err or "panicked" in err:
            fails.append("panic")
        if case.stdout and case.stdout not in out:
            fails.append(f"stdout lacks {case.stdout!r}")
        if rss_mib > case.max_rss_mib:
            fails.append(f"peak RSS {rss_mib:.0f} MiB > {case.max_rss_mib} MiB")
        left = {p.name for p in d.iterdir()}
        if left != case.left:
            fails.append(f"files left: {sorted(left - case.left)}, missing: {sorted(case.left - left)}")
        if fails:
            fails.append(f"stderr: {err[:500]!r}")
        return fails


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "wavetrace"))
    ap.add_argument("-k", help="run only the cases whose name contains this")
    a = ap.parse_args()
    failed = 0
    for case in CASES:
        if a.k and a.k not in case.name:
            continue
        t0 = time.time()
        fails = run_case(case, a.bin)
        status = "ok" if not fails else "FAILED"
        print(f"{case.name:<30} {status} ({time.time() - t0:.1f} s)")
        for f in fails:
            print(f"    {f}")
        failed += bool(fails)
    print(f"{failed} failed" if failed else "all cases passed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
