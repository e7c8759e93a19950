#!/usr/bin/env python3
"""Worst-case stack depth over GCC .ci call graphs (-fcallgraph-info=su).

Walks every path from the estimator's public entry points; a function's cost
is its own frame plus its deepest callee. Calls out of the analysed objects
(libc such as memcpy) count as 0 and are listed; recursion, dynamic frames and
indirect calls are reported, since the bound does not cover them.
"""
import argparse
import os
import re
import sys

NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
SIZE = re.compile(r'\\n(\d+) bytes \((static|dynamic[^)]*)\)')


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--limit", type=int, default=65536)
    ap.add_argument("--roots", default=r"hbeo::Estimator::(init|begin|step|run|estimate)\(")
    a = ap.parse_args()
    size, label, dynamic, edges = {}, {}, set(), {}
    for d in a.dirs:
        for root, _, files in os.walk(d):
            for f in files:
                if not f.endswith(".ci"):
                    continue
                for line in open(os.path.join(root, f), encoding="utf-8", errors="replace"):
                    m = NODE.search(line)
                    if m:
                        title, lab = m.group(1), m.group(2)
                        s = SIZE.search(lab)
                        label.setdefault(title, lab.split("\\n")[0])
                        if s:
                            size[title] = max(size.get(title, 0), int(s.group(1)))
                            # "dynamic,bounded" (stack realignment) is covered by
                            # the stated size; plain "dynamic" (alloca, VLA) is not.
                            if s.group(2) == "dynamic":
                                dynamic.add(title)
                        continue
                    m = EDGE.search(line)
                    if m:
                        edges.setdefault(m.group(1), set()).add(m.group(2))
    roots = [t for t in size if re.search(a.roots, label.get(t, ""))]
    if not roots:
        print("stack_usage: no entry points found (was -fcallgraph-info=su used?)")
        return 2
    memo, external, recursion = {}, set(), set()

    def depth(t, stack):
        if t in memo:
            return memo[t]
        if t in stack:
            recursion.add(label.get(t, t))
            return 0, [t]
        if t not in size:
            external.add(label.get(t, t))
            return 0, [t]
        stack.add(t)
        best, path = 0, []
        for c in sorted(edges.get(t, ())):
            dd, pp = depth(c, stack)
            if dd > best:
                best, path = dd, pp
        stack.discard(t)
        memo[t] = (size[t] + best, [t] + path)
        return memo[t]

    worst = 0
    for r in sorted(roots, key=lambda t: label[t]):
        d, p = depth(r, set())
        worst = max(worst, d)
        print(f"{d:8d} bytes  {label[r]}")
        for t in p:
            print(f"           {size.get(t, 0):6d}  {label.get(t, t)}")
    if external:
        print("calls outside the analysed code (counted as 0):", ", ".join(sorted(external)[:20]))
    if dynamic:
        print("unbounded dynamic frames:", ", ".join(sorted(label[t] for t in dynamic)))
    if recursion:
        print("recursion:", ", ".join(sorted(recursion)))
    print(f"worst case: {worst} bytes (limit {a.limit})")
    return 0 if worst <= a.limit and not dynamic and not recursion else 1


if __name__ == "__main__":
    sys.exit(main())
