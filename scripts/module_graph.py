#!/usr/bin/env python3
"""The import graph between wavetrace's top-level modules (the layer
folders of ARCHITECTURE.md), from `crate::X` paths in src/ (comments and doc
links excluded). Prints the edges, then the import cycles (strongly
connected components of more than one module), and exits 1 if there is a
cycle, an import that goes up or sideways in LAYERS, an engine that imports
the dispatcher or the other engine, or a cycle between the sibling files of
one of the grouping folders (FLAT). Usage: scripts/module_graph.py [--dot]"""
import pathlib, re, sys

src = pathlib.Path(__file__).resolve().parent.parent / "src"
# Lowest first; a module imports only from layers below its own.
LAYERS = [["math", "memory"], ["frame", "geometry"], ["accel", "io"], ["scene"], ["transport"],
          ["reference", "wavefront"], ["render"], ["tools"], ["bench"]]
rank = {m: i for i, ms in enumerate(LAYERS) for m in ms}
# Folders whose files are peers (no parent mod.rs logic): their files must
# not import each other in a cycle either.
FLAT = ["math", "frame", "transport", "tools"]
inner = {}
edges = {}
for f in sorted(src.rglob("*.rs")):
    rel = f.relative_to(src).parts
    if rel[0] in ("main.rs", "lib.rs", "bin"):
        continue
    mod = rel[0].removesuffix(".rs")
    if mod == "cli":
        continue  # the binary's own module tree, above the library
    code = "\n".join(l.split("//")[0] for l in f.read_text().splitlines())
    uses = set(re.findall(r"\bcrate::(\w+)", code))
    # `use crate::{a, b::c}` groups
    for grp in re.findall(r"use crate::\{([^}]*)\}", code):
        uses |= {g.strip().split("::")[0] for g in grp.split(",") if g.strip()}
    if mod in FLAT and len(rel) > 1 and rel[1] != "mod.rs":
        me = rel[1].removesuffix(".rs")
        inner.setdefault(mod, {}).setdefault(me, set()).update(
            u for u in re.findall(rf"\bcrate::{mod}::(\w+)", code) if u != me)
    edges.setdefault(mod, set()).update(u for u in uses if u != mod and (src / f"{u}.rs").exists() or (src / u).is_dir())
    edges[mod].discard(mod)

if "--dot" in sys.argv:
    print("digraph modules {")
    for m, us in sorted(edges.items()):
        for u in sorted(us):
            print(f"  {m} -> {u};")
    print("}")
    sys.exit(0)

for m, us in sorted(edges.items()):
    print(f"{m:10} -> {', '.join(sorted(us))}")

# Tarjan's strongly connected components.
def cycles(edges):
  index, low, stack, on, sccs, n = {}, {}, [], set(), [], [0]
  def visit(v):
      index[v] = low[v] = n[0]; n[0] += 1; stack.append(v); on.add(v)
      for w in edges.get(v, ()):
          if w not in index:
              visit(w); low[v] = min(low[v], low[w])
          elif w in on:
              low[v] = min(low[v], index[w])
      if low[v] == index[v]:
          c = []
          while True:
              w = stack.pop(); on.discard(w); c.append(w)
              if w == v:
                  break
          sccs.append(c)
  for v in list(edges):
      if v not in index:
          visit(v)
  return [sorted(c) for c in sccs if len(c) > 1]
bad = cycles(edges)
for folder, g in sorted(inner.items()):
    for c in cycles(g):
        bad.append([f"{folder}::{m}" for m in c])
for c in bad:
    print("cycle:", " <-> ".join(c))
for e, other in (("reference", "wavefront"), ("wavefront", "reference")):
    for forbidden in (other, "render"):
        if forbidden in edges.get(e, ()):
            print(f"layering: {e} imports {forbidden}")
            bad.append([e, forbidden])
for m, us in sorted(edges.items()):
    if m not in rank:
        print(f"layering: {m} is in no layer of LAYERS")
        bad.append([m])
        continue
    for u in sorted(us):
        if rank.get(u, len(LAYERS)) >= rank[m]:
            print(f"layering: {m} imports {u}, which is not in a lower layer")
            bad.append([m, u])
print("no cycles" if not bad else f"{len(bad)} problems")
sys.exit(1 if bad else 0)
