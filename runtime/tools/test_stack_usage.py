#!/usr/bin/env python3
"""Tests of stack_usage.py on small made-up .ci call graphs (no compiler).

   python3 runtime/tools/test_stack_usage.py     (check-stack runs it first)
"""
import os
import subprocess
import sys
import tempfile

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "stack_usage.py")


def node(title, name, size=None, kind="static", where="fake.cpp"):
    lab = name + f"\\n{where}:1:1"
    if size is not None:
        lab += f"\\n{size} bytes ({kind})"
    return f'node: {{ title: "{title}" label: "{lab}" }}\n'


def edge(src, dst, where=None):
    extra = f' label: "{where}"' if where else ""
    return f'edge: {{ sourcename: "{src}" targetname: "{dst}"{extra} }}\n'


INDIRECT = 'node: { title: "__indirect_call" label: "Indirect Call Placeholder" shape : ellipse }\n'

STEP = "hbeo::Status hbeo::Estimator::step(hbeo::Candidate*)"
RUN = "hbeo::Status hbeo::Estimator::run(hbeo::ClockFn, void*, uint64_t)"
CONV = "void hbeo::kernels::conv2d_f32(const Conv2dShape&, const float*, const float*, const float*, Act, float*)"
CONV_REF = "void hbeo::kernels::conv2d_f32_ref(const Conv2dShape&, const float*, const float*, const float*, Act, float*)"
DISPATCH = "/src/kernels/src/dispatch.cpp"
CONV_AVX2 = "void hbeo::kernels::conv2d_f32__avx2(const Conv2dShape&, const float*, const float*, const float*, Act, float*)"


def graph(*parts):
    return 'graph: { title: "fake.cpp"\n' + "".join(parts) + "}\n"


# step (100) -> conv2d_f32 (50) -> [table] conv2d_f32_ref (1000) | __avx2 (200)
# run (40) -> [ClockFn, budget 512] and -> step
BASE = graph(
    node("step", STEP, 100), node("conv", CONV, 50, where=DISPATCH), node("ref", CONV_REF, 1000),
    node("avx2", CONV_AVX2, 200), node("run", RUN, 40), INDIRECT,
    edge("step", "conv", "fake.cpp:2:1"), edge("conv", "__indirect_call", "fake.cpp:3:1"),
    edge("run", "__indirect_call", "fake.cpp:4:1"), edge("run", "step", "fake.cpp:5:1"))


def run(ci, *args):
    with tempfile.TemporaryDirectory() as d:
        with open(os.path.join(d, "fake.cpp.ci"), "w") as f:
            f.write(ci)
        p = subprocess.run([sys.executable, SCRIPT, d, *args], capture_output=True, text=True)
        return p.returncode, p.stdout + p.stderr


def check(name, cond, out):
    if not cond:
        print(f"test_stack_usage: FAIL: {name}\n{out}")
        sys.exit(1)
    print(f"test_stack_usage: ok: {name}")


def main():
    # The deepest table target counts: run 40 + step 100 + conv 50 + ref 1000.
    rc, out = run(BASE, "--limit", "1190")
    check("indirect kernel call counted, within limit", rc == 0 and "worst case: 1190 bytes" in out
          and "conv2d_f32_ref" in out.split("worst path")[1], out)
    rc, out = run(BASE, "--limit", "1189")
    check("one byte over the limit fails", rc == 1 and "FAIL" in out, out)
    # The clock budget is the deeper branch of run once it exceeds step's path.
    rc, out = run(BASE, "--limit", "100000", "--clock-budget", "2000")
    check("ClockFn budget counted", rc == 0 and "worst case: 2040 bytes" in out and "ClockFn" in out, out)
    # An indirect call that the table does not cover fails the check.
    ci = BASE[:-2] + edge("step", "__indirect_call", "fake.cpp:9:1") + "}\n"
    rc, out = run(ci, "--limit", "100000")
    check("unresolved indirect call fails", rc == 1 and "no entry in INDIRECT" in out, out)
    # A table entry with no target in the analysed code (stale table) fails.
    ci = graph(node("step", STEP, 100), node("conv", CONV, 50, where=DISPATCH), INDIRECT,
               edge("step", "conv"), edge("conv", "__indirect_call", "fake.cpp:3:1"))
    rc, out = run(ci, "--limit", "100000")
    check("table entry matching nothing fails", rc == 1 and "matches no function" in out, out)
    # An unbounded dynamic frame (alloca) fails.
    ci = graph(node("step", STEP, 100, "dynamic"))
    rc, out = run(ci, "--limit", "100000")
    check("dynamic frame fails", rc == 1 and "unbounded dynamic" in out, out)
    # The caller's parallel-for: its budget, then the task it calls back and
    # the task's callees; run_parallel's clock read as well.
    RUNP = "hbeo::Status hbeo::Estimator::run_parallel(hbeo::ClockFn, void*, uint64_t)"
    TASK = "static void hbeo::Estimator::score_task(void*, int, int)"
    # run 40 + run_parallel 64 + max(clock 500, hook 500 + task 8 + deep 3000)
    ci = graph(node("run", RUN, 40), node("runp", RUNP, 64), node("task", TASK, 8),
               node("deep", "void deep()", 3000), INDIRECT, edge("run", "runp"),
               edge("runp", "__indirect_call", "fake.cpp:7:1"), edge("task", "deep"))
    rc, out = run(ci, "--limit", "100000", "--clock-budget", "500")
    check("parallel-for budget and its callback counted", rc == 0 and "worst case: 3612 bytes" in out
          and "ParallelFor" in out and "deep" in out.split("worst path")[1], out)
    # The default limit rejects a frame far above today's worst case (the old
    # 64 KiB limit would have passed it).
    ci = graph(node("step", STEP, 16384))
    rc, out = run(ci)
    check("default limit rejects 16 KiB", rc == 1 and "FAIL" in out, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
