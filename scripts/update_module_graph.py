#!/usr/bin/env python3
"""Rewrite the module graph in ARCHITECTURE.md from scripts/module_graph.py
(run from the repository root after adding or rewiring a module)."""
import subprocess,re
g=subprocess.run(["python3","scripts/module_graph.py"],capture_output=True,text=True).stdout.strip()
p='ARCHITECTURE.md'; s=open(p).read()
a=s.index("on a cycle; `tests/layers.rs` runs it):\n\n```\n")+len("on a cycle; `tests/layers.rs` runs it):\n\n```\n")
b=s.index("```",a)
s=s[:a]+g+"\n"+s[b:]
open(p,'w').write(s)
