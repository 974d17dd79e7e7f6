#!/usr/bin/env python3
"""Check that the CPU check (src/math/cpu.rs) runs on any x86-64 CPU.

The binary is compiled for AVX2 (.cargo/config.toml), so the compiler may
use AVX, AVX2, BMI and LZCNT instructions anywhere in it. The start-up
check must not: it runs, from .init_array, on CPUs that may lack them.
This script disassembles BINARY and follows every .init_array entry
(the check, std's argument capture, the C runtime's frame_dummy) through
direct calls and jumps, GOT slots and code addresses they load, and fails
on any instruction beyond baseline x86-64 (SSE2): a VEX/EVEX-encoded one
(mnemonic v..., AVX-512 mask k...), a 256/512-bit register, or a
BMI1/BMI2/LZCNT/POPCNT/MOVBE/ADX one. Calls into shared libraries (libc's
write, getenv, _exit) are not followed: libc picks its own variants by CPU.

Usage: scripts/check_startup_code.py [BINARY] [--root NAME] [-v]
  BINARY defaults to target/release/wavetrace; --root adds the functions
  whose (mangled) name contains NAME as roots (a self-test:
  `--root real_main` must fail); -v lists the functions followed.
Exit 0 clean, 1 a forbidden instruction is reachable, 2 cannot check.
"""
import re
import subprocess
import sys

FORBIDDEN = {"popcnt", "lzcnt", "tzcnt", "andn", "bextr", "blsi", "blsmsk", "blsr", "bzhi", "mulx", "pdep", "pext",
             "rorx", "sarx", "shlx", "shrx", "movbe", "adcx", "adox", "crc32"}


def main():
    args, extra, verbose = sys.argv[1:], [], False
    if "-v" in args:
        args.remove("-v")
        verbose = True
    while "--root" in args:
        i = args.index("--root")
        extra.append(args[i + 1])
        del args[i:i + 2]
    binary = args[0] if args else "target/release/wavetrace"
    try:
        dis = subprocess.run(["objdump", "-d", "--no-show-raw-insn", "-w", binary], capture_output=True, text=True,
                             check=True).stdout
        rel = subprocess.run(["readelf", "-rW", binary], capture_output=True, text=True, check=True).stdout
        sec = subprocess.run(["readelf", "-SW", binary], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError) as e:
        print(f"error: cannot disassemble {binary}: {e}", file=sys.stderr)
        return 2

    # Functions: start address -> (name, [(addr, mnemonic, operands)]).
    funcs, cur = {}, None
    head = re.compile(r"^([0-9a-f]+) <(.+)>:$")
    line = re.compile(r"^\s+([0-9a-f]+):\s+(\S+)\s*(.*)$")
    for l in dis.splitlines():
        m = head.match(l)
        if m:
            cur = int(m.group(1), 16)
            funcs[cur] = (m.group(2), [])
            continue
        m = line.match(l)
        if m and cur is not None:
            funcs[cur][1].append((int(m.group(1), 16), m.group(2), m.group(3)))
    starts = sorted(funcs)

    # Relocations: slot address -> target address (R_X86_64_RELATIVE addend)
    # or None (a symbol from a shared library).
    slots = {}
    for l in rel.splitlines():
        f = l.split()
        if len(f) >= 4 and re.fullmatch(r"[0-9a-f]{8,16}", f[0]):
            # RELATIVE: the addend; GLOB_DAT/JUMP_SLOT: the symbol's value,
            # 0 where it lives in a shared library.
            v = int(f[3], 16) if re.fullmatch(r"[0-9a-f]+", f[3]) else 0
            slots[int(f[0], 16)] = v or None

    init = None
    for l in sec.splitlines():
        m = re.search(r"\.init_array\s+\S+\s+([0-9a-f]+)\s+[0-9a-f]+\s+([0-9a-f]+)", l)
        if m:
            init = (int(m.group(1), 16), int(m.group(2), 16))
    if init is None:
        print(f"error: {binary} has no .init_array", file=sys.stderr)
        return 2
    roots = [slots[a] for a in range(init[0], init[0] + init[1], 8) if slots.get(a)]
    if not any("require_compiled_features" in funcs.get(r, ("",))[0] for r in roots):
        print("error: the CPU check (wavetrace::math::cpu::require_compiled_features) is not an .init_array entry",
              file=sys.stderr)
        return 1

    def refs(ops):
        """Code addresses an instruction may transfer control to or load."""
        out = []
        for m in re.finditer(r"(?:^|[\s,*#])(0x)?([0-9a-f]+) <", ops):
            out.append(int(m.group(2), 16))
        return out

    roots += [a for a in starts if any(x in funcs[a][0] for x in extra)]
    seen, stack, bad = set(), list(roots), []
    while stack:
        f = stack.pop()
        if f in seen or f not in funcs:
            continue
        seen.add(f)
        name, insns = funcs[f]
        for addr, mn, ops in insns:
            if mn.startswith(("v", "k")) or mn in FORBIDDEN or re.search(r"%[yz]mm", ops):
                bad.append(f"{name} at {addr:#x}: {mn} {ops}")
            for t in refs(ops):
                if t in slots:  # a GOT slot: follow what it points to
                    t = slots[t]
                    if t is None:
                        continue
                if t in funcs and t != f:
                    stack.append(t)
    if verbose:
        for f in sorted(seen):
            print(f"  {f:#x} {funcs[f][0]}")
    print(f"check_startup_code: {len(seen)} functions reachable from {len(roots)} .init_array entries")
    if bad:
        print(f"error: {len(bad)} instructions beyond baseline x86-64 reachable before the CPU check passes:")
        for b in bad[:40]:
            print("  " + b)
        return 1
    print("check_startup_code: ok, baseline x86-64 only")
    return 0


if __name__ == "__main__":
    sys.exit(main())
