#!/usr/bin/env python3
"""Worst-case stack depth over GCC .ci call graphs (-fcallgraph-info=su).

Walks every path from the estimator's public entry points; a function's cost
is its own frame plus its deepest callee. Calls out of the analysed objects
(libc such as memcpy) count as 0 and are listed.

Indirect calls (GCC writes them as edges to "Indirect Call Placeholder") are
resolved with INDIRECT below: for each function that calls through a function
pointer, the set of functions that pointer can hold (matched by name or type
in the analysed code), or, for a pointer the caller supplies (ClockFn), a
stated stack budget for the caller's function. The deepest target is added
like a direct callee. An indirect call in a reachable function that no entry
covers, an entry that matches no function, recursion and unbounded dynamic
frames (alloca, VLA) all fail the check, since the bound would not hold.
"""
import argparse
import os
import re
import sys

# Default bound: the measured worst case plus about 1.5 KiB, rounded to a
# whole KiB. Measured 2026-12-18 (GCC 12, Release, indirect calls included,
# the caller's parallel-for and clock at their budgets): 9 680 bytes on
# x86-64, 9 776 on aarch64, on the parallel-steps path through the pinhole
# render's orthographic pass (ortho_fitted_nearest, 6.7 KiB); 8 200 / 7 504
# before the parallel steps and the fast perspective path. docs/runtime.md,
# "Memory layout".
DEFAULT_LIMIT = 11264

# The caller's deadline clock (Budget::clock / Estimator::run's ClockFn,
# estimator.h) is not in the analysed code; it may use this much stack
# (docs/runtime.md, "Memory layout").
CLOCK_BUDGET = 512

NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"(?: label: "([^"]*)")?')
SIZE = re.compile(r'\\n(\d+) bytes \((static|dynamic[^)]*)\)')
INDIRECT_TITLE = "__indirect_call"

# Indirect call sites: (what, calling function, targets); the first entry
# whose caller matches applies to all of that function's indirect calls. The
# calling function is a regex over its demangled name followed by "@" and the
# file that defines it. Targets: a regex over the demangled names of the
# analysed functions (the caller itself excluded); ("type", prototype): every
# analysed function of that prototype's type (return and parameter types,
# namespaces ignored); "same-type": every analysed function of the caller's
# own type, as for a dispatcher that forwards its arguments through the
# kernel table; "clock": the caller's ClockFn at --clock-budget bytes;
# ("hook", regex): the caller's function (ParallelFor) at --clock-budget bytes,
# which calls back the functions the regex names. Every entry whose caller
# matches applies (run_parallel calls both the clock and the parallel-for).
INDIRECT = [
    ("ClockFn: the caller's deadline clock",
     r"^hbeo::Status hbeo::Estimator::run\(", "clock"),
    ("ClockFn: the caller's deadline clock (parallel steps)",
     r"^hbeo::Status hbeo::Estimator::run_parallel\(", "clock"),
    ("ParallelFor: the caller's parallel-for, which calls score_task",
     r"^hbeo::Status hbeo::Estimator::run_parallel\(",
     ("hook", r"hbeo::Estimator::score_task\(")),
    ("TermFn: verifier terms (pipeline.h), every function of that type",
     r"^void hbeo::verify\(",
     ("type", "void f(const ScoreTerm&, const ScoreInput&, Candidate*)")),
    ("DrawFn: proposal draws (pipeline.h), every function of that type",
     r"^void hbeo::propose\(",
     ("type", "void f(const ProposalContext&, int, float*)")),
    ("OrthoSpanFn: raycast span kernels, every function of that type",
     r"\(.*OrthoSpanFn[,)]",
     ("type", "void f(const Tracer&, const RayDir&, const float*, const float*, const float*, int, uint8_t*, float*)")),
    ("PinholeSpanFn: pinhole span kernels, every function of that type",
     r"\(.*PinholeSpanFn[,)]",
     ("type", "void f(const Tracer&, const PinholeRays&, const float*, float, int, uint8_t*, float*)")),
    ("ProjectedBoxFn: projected-box kernels, every function of that type",
     r"\(.*ProjectedBoxFn[,)]",
     ("type", "void f(const VoxelGrid&, const Box&, const CornerTables&, ProjectedBox*)")),
    ("ISA rows: cpu_has probes (dispatch.cpp)",
     r"hbeo::kernels::(\{anonymous\}::\w+\(|isa_available\(|isa_force\().*@.*kernels/src/dispatch\.cpp$",
     r"hbeo::kernels::\{anonymous\}::cpu_\w+\(\)$"),
    # conv2d_f32, fc_f32, decode_s8_f32, sdf_f32_u8, sdf_error_frobenius, ...:
    # every variant of the build (__avx2, __sse2, __neon, _ref) has the
    # dispatcher's type.
    ("kernel table (dispatch.cpp): every function of the dispatcher's type",
     r"^[^(]*hbeo::kernels::\w+\(.*@.*kernels/src/dispatch\.cpp$", "same-type"),
]


def signature(name):
    """(return type, parameter types) of a demangled name, namespaces dropped."""
    name = re.sub(r" \[with .*\]$", "", name)
    i = name.find("(")
    if i < 0:
        return None
    head, params = name[:i], name[i:]
    ret = head.rsplit(" ", 1)[0] if " " in head else ""
    norm = lambda x: re.sub(r"\s+", "", re.sub(r"(\w+|\{anonymous\})::", "", x))
    return norm(ret), norm(params)


def load(dirs):
    size, label, dynamic, edges, sites, where = {}, {}, set(), {}, {}, {}
    for d in dirs:
        for root, _, files in os.walk(d):
            for f in sorted(files):
                if not f.endswith(".ci"):
                    continue
                for line in open(os.path.join(root, f), encoding="utf-8", errors="replace"):
                    m = NODE.search(line)
                    if m:
                        title, lab = m.group(1), m.group(2)
                        s = SIZE.search(lab)
                        label.setdefault(title, lab.split("\\n")[0])
                        if s:
                            parts = lab.split("\\n")
                            label[title] = parts[0]
                            where[title] = parts[1].split(":")[0] if len(parts) > 2 else ""
                            size[title] = max(size.get(title, 0), int(s.group(1)))
                            # "dynamic,bounded" (stack realignment) is covered by
                            # the stated size; plain "dynamic" (alloca, VLA) is not.
                            if s.group(2) == "dynamic":
                                dynamic.add(title)
                        continue
                    m = EDGE.search(line)
                    if m:
                        src, dst, at = m.group(1), m.group(2), m.group(3) or "?"
                        if dst == INDIRECT_TITLE:
                            sites.setdefault(src, set()).add(at)
                        else:
                            edges.setdefault(src, set()).add(dst)
    return size, label, dynamic, edges, sites, where


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--limit", type=int, default=DEFAULT_LIMIT)
    ap.add_argument("--clock-budget", type=int, default=CLOCK_BUDGET,
                    help="stack bytes allowed to the caller's ClockFn")
    ap.add_argument("--roots", default=r"hbeo::Estimator::(init|begin|step|run|estimate)\(")
    a = ap.parse_args()
    size, label, dynamic, edges, sites, where = load(a.dirs)
    roots = [t for t in size if re.search(a.roots, label.get(t, ""))]
    if not roots:
        print("stack_usage: no entry points found (was -fcallgraph-info=su used?)")
        return 2

    # Resolve each indirect call site to its possible targets.
    problems = []
    resolved = {}  # caller title -> [(what, target title)]
    for src in sites:
        name = label.get(src, src)
        entries = [e for e in INDIRECT if re.search(e[1], f"{name}@{where.get(src, '')}")]
        if not entries:
            continue  # reported below if reachable
        for what, _, targets in entries:
            if targets == "clock" or (isinstance(targets, tuple) and targets[0] == "hook"):
                pseudo = f"<{what}: budget {a.clock_budget} bytes>"
                size[pseudo], label[pseudo] = a.clock_budget, pseudo
                resolved.setdefault(src, []).append((what, pseudo))
                if targets != "clock":
                    back = [t for t in size if re.search(targets[1], label.get(t, ""))]
                    if not back:
                        problems.append(f"indirect-call table entry '{what}' calls back no function; "
                                        f"update INDIRECT in {sys.argv[0]}")
                    edges.setdefault(pseudo, set()).update(back)
                continue
            if targets == "same-type" or isinstance(targets, tuple):
                sig = signature(name if targets == "same-type" else targets[1])
                found = [t for t in size if t != src and signature(label.get(t, "")) == sig]
            else:
                found = [t for t in size if t != src and re.search(targets, label.get(t, ""))]
            if not found:
                problems.append(f"indirect-call table entry '{what}' matches no function "
                                f"(called from {name}); update INDIRECT in {sys.argv[0]}")
            resolved.setdefault(src, []).extend((what, t) for t in found)

    memo, external, recursion, unresolved = {}, set(), set(), set()

    def depth(t, stack):
        if t in memo:
            return memo[t]
        if t in stack:
            recursion.add(label.get(t, t))
            return 0, [(t, None)]
        if t not in size:
            external.add(label.get(t, t))
            return 0, [(t, None)]
        if t in sites and t not in resolved:
            unresolved.add(f"{label.get(t, t)} at {', '.join(sorted(sites[t]))}")
        stack.add(t)
        best, path = 0, []
        callees = [(c, None) for c in sorted(edges.get(t, ()))]
        callees += sorted((c, what) for what, c in resolved.get(t, ()))
        for c, via in callees:
            dd, pp = depth(c, stack)
            if dd > best:
                best, path = dd, [(pp[0][0], via)] + pp[1:]
        stack.discard(t)
        memo[t] = (size[t] + best, [(t, None)] + path)
        return memo[t]

    def show(p):
        for t, via in p:
            note = f"   [indirect: {via}]" if via else ""
            print(f"           {size.get(t, 0):6d}  {label.get(t, t)}{note}")

    worst, worst_root, worst_path = 0, None, []
    for r in sorted(roots, key=lambda t: label[t]):
        d, p = depth(r, set())
        if d > worst:
            worst, worst_root, worst_path = d, r, p
        print(f"{d:8d} bytes  {label[r]}")
        show(p)
    if external:
        print("calls outside the analysed code (counted as 0):", ", ".join(sorted(external)[:20]))
    print("indirect calls counted:")
    for src in sorted(resolved, key=lambda s: label.get(s, s)):
        for what in sorted({w for w, _ in resolved[src]}):
            n = sum(1 for w, _ in resolved[src] if w == what)
            print(f"  {label.get(src, src)}: {what} ({n} target{'s' if n != 1 else ''})")
    if dynamic:
        problems.append("unbounded dynamic frames: " + ", ".join(sorted(label[t] for t in dynamic)))
    if recursion:
        problems.append("recursion: " + ", ".join(sorted(recursion)))
    if unresolved:
        problems.append("indirect calls with no entry in INDIRECT (not bounded): " + "; ".join(sorted(unresolved)))
    for p in problems:
        print("stack_usage: " + p)
    print(f"worst path ({worst} bytes, from {label.get(worst_root, worst_root)}):")
    show(worst_path)
    verdict = "ok" if worst <= a.limit and not problems else "FAIL"
    print(f"worst case: {worst} bytes (limit {a.limit}, clock budget {a.clock_budget}): {verdict}")
    return 0 if verdict == "ok" else 1


if __name__ == "__main__":
    sys.exit(main())
