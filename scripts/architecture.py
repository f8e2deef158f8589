#!/usr/bin/env python3
"""The module graph of bisector, drawn from the code's own #include lines.

Each top-level source folder is a module (docs/architecture.md). A file of module A that
includes <bisector/B/...> is an arrow A -> B (the core types, <bisector/*.h>, live in core/).
Third-party headers are checked against the adapter rule: each library is included only by
the files listed for it below (one adapter file, or one small module).

  scripts/architecture.py --check            exit 1 on a cycle or a library outside its adapter
  scripts/architecture.py --dot FILE         write the graph in Graphviz's DOT language
  scripts/architecture.py --render DIR       DOT, SVG and PNG (needs graphviz's dot) into DIR
  scripts/architecture.py --table            per module: what it includes, with file counts
"""
import argparse
import fnmatch
import os
import re
import shutil
import subprocess
import sys
from collections import defaultdict

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Libraries (modules) in their layer order, bottom first, then the programs on top.
LIBRARIES = ["core", "drivers", "replay", "pipeline", "synth", "recognizer", "live", "viz", "monitor"]
PROGRAMS = ["apps", "python", "bench", "fuzz"]
# The folder a module's code lives in, where it differs from its name.
FOLDER = {}
SOURCE_EXT = (".h", ".hpp", ".cpp", ".cc")
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]', re.M)

# Third-party headers (a prefix of the include path) and the files allowed to include them.
# Eigen, fmt, spdlog and the standard library are vocabulary, used everywhere.
ADAPTERS = {
    "libqhull_r/": ["pipeline/src/ibs_qhull.cpp"],
    "sqlite3.h": ["recognizer/src/sql_sqlite.cpp"],
    "libpq-fe.h": ["recognizer/src/sql_postgres.cpp"],
    "libusb": ["drivers/src/transport/usb_transport.cpp"],
    "linux/can": ["drivers/src/transport/can_transport.cpp"],
    "assimp/": ["pipeline/src/object_mesh_assimp.cpp"],
    "nanoflann": ["pipeline/src/point_tree.h"],
    "cairo": ["viz/src/canvas_cairo.cpp"],
    "boost/beast": ["monitor/src/beast.h"],
    "boost/asio": ["drivers/src/transport/*", "live/src/*", "monitor/src/server.cpp", "monitor/src/beast.h"],
    "toml++/": ["core/include/bisector/toml_util.h"],
    "nlohmann/": ["monitor/*", "viz/*", "apps/*", "live/src/sinks.cpp", "synth/src/dataset.cpp"],
    "pybind11/": ["python/*"],
    "CLI/": ["apps/*"],
}


def module_dirs():
    for m in LIBRARIES + PROGRAMS:
        d = os.path.join(ROOT, FOLDER.get(m, m))
        if os.path.isdir(d):
            yield m, d


def sources(d):
    for base, dirs, files in os.walk(d):
        dirs[:] = [x for x in dirs if not x.startswith(".") and x not in ("node_modules", "corpus")]
        for f in sorted(files):
            if f.endswith(SOURCE_EXT):
                yield os.path.join(base, f)


def target_module(inc):
    """The module an include names, or None for a third-party or standard header."""
    if not inc.startswith("bisector/"):
        return None
    rest = inc[len("bisector/"):]
    if "/" not in rest:
        return "core"
    head = rest.split("/", 1)[0]
    return head if head in LIBRARIES else None


def scan():
    edges = defaultdict(lambda: defaultdict(int))  # a -> b -> files
    libs = defaultdict(list)  # library prefix -> files including it
    for m, d in module_dirs():
        for path in sources(d):
            rel = os.path.relpath(path, ROOT)
            with open(path, encoding="utf-8", errors="replace") as f:
                text = f.read()
            seen = set()
            for inc in INCLUDE.findall(text):
                t = target_module(inc)
                if t and t != m and t not in seen:
                    seen.add(t)
                    edges[m][t] += 1
                for lib in ADAPTERS:
                    if inc.startswith(lib) and rel not in libs[lib]:
                        libs[lib].append(rel)
    return edges, libs


def cycles(edges):
    found, state = [], {}

    def visit(n, stack):
        state[n] = 1
        stack.append(n)
        for t in edges.get(n, {}):
            if state.get(t) == 1:
                found.append(stack[stack.index(t):] + [t])
            elif t not in state:
                visit(t, stack)
        stack.pop()
        state[n] = 2

    for n in list(edges):
        if n not in state:
            visit(n, [])
    return found


def upward(edges):
    """Arrows from a library to one above it in LIBRARIES (or to a program)."""
    rank = {m: i for i, m in enumerate(LIBRARIES)}
    bad = []
    for a, ts in edges.items():
        for b in ts:
            if b in PROGRAMS or (a in rank and b in rank and rank[b] > rank[a]):
                bad.append((a, b))
    return bad


def adapter_violations(libs):
    bad = []
    for lib, files in libs.items():
        allowed = ADAPTERS[lib]
        for f in files:
            if not any(fnmatch.fnmatch(f, p) for p in allowed):
                bad.append((lib, f))
    return bad


# Checked, but left out of the picture (they use everything, and would hide the layers).
UNDRAWN = {"bench", "fuzz"}


def dot(edges, libs):
    edges = {a: ts for a, ts in edges.items() if a not in UNDRAWN}
    out = ["digraph bisector {", '  rankdir=BT; node [shape=box, style="rounded,filled", fontname="Helvetica"];',
           '  edge [color="#555555"];']
    present = {m for m, _ in module_dirs()}
    for m in LIBRARIES:
        if m in present:
            label = m if m not in FOLDER else f"{m}\\n({FOLDER[m]}/)"
            out.append(f'  "{m}" [label="{label}", fillcolor="#dde8f5"];')
    for m in PROGRAMS:
        if m in present and m not in UNDRAWN:
            out.append(f'  "{m}" [fillcolor="#f3e6cc"];')
    # Third-party libraries under the module that adapts them.
    for lib, files in sorted(libs.items()):
        owners = sorted({next((m for m, d in module_dirs() if f.startswith(FOLDER.get(m, m) + "/")), "?")
                         for f in files})
        name = lib.rstrip("/").replace(".h", "")
        out.append(f'  "lib:{name}" [label="{name}", shape=ellipse, fillcolor="#eeeeee", fontsize=10];')
        for o in owners:
            out.append(f'  "{o}" -> "lib:{name}" [style=dashed, color="#999999"];')
    for a in sorted(edges):
        for b in sorted(edges[a]):
            out.append(f'  "{a}" -> "{b}" [label="{edges[a][b]}", fontsize=9];')
    out.append("}")
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--dot")
    ap.add_argument("--render")
    ap.add_argument("--table", action="store_true")
    a = ap.parse_args()
    edges, libs = scan()
    if a.table or not (a.check or a.dot or a.render):
        for m in sorted(edges):
            print(f"{m:11s} -> " + ", ".join(f"{t} ({n})" for t, n in sorted(edges[m].items())))
        for lib, files in sorted(libs.items()):
            print(f"{lib:13s} in " + ", ".join(files))
    if a.dot:
        with open(a.dot, "w") as f:
            f.write(dot(edges, libs))
    if a.render:
        os.makedirs(a.render, exist_ok=True)
        path = os.path.join(a.render, "architecture.dot")
        with open(path, "w") as f:
            f.write(dot(edges, libs))
        if not shutil.which("dot"):
            sys.exit("no graphviz 'dot' on PATH (apt-get install graphviz): wrote " + path + " only")
        for fmt in ("svg", "png"):
            subprocess.run(["dot", "-T" + fmt, path, "-o", os.path.join(a.render, "architecture." + fmt)], check=True)
        print("wrote", ", ".join(os.path.join(a.render, "architecture." + x) for x in ("dot", "svg", "png")))
    if a.check:
        problems = []
        for c in cycles(edges):
            problems.append("include cycle: " + " -> ".join(c))
        for x, y in upward(edges):
            problems.append(f"{x} includes {y}, which sits above it (scripts/architecture.py LIBRARIES)")
        for lib, f in adapter_violations(libs):
            problems.append(f"{f} includes {lib}, outside its adapter ({', '.join(ADAPTERS[lib])})")
        for p in problems:
            print("!!", p)
        if problems:
            sys.exit(1)
        print(f"module graph: {sum(len(t) for t in edges.values())} arrows among {len(edges)} modules, "
              f"no cycle, none upward; {len(libs)} libraries, each in its adapter")


if __name__ == "__main__":
    main()
