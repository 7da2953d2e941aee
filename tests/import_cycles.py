#!/usr/bin/env python3
"""Fail if files of one crate import each other in a circle.

A file depends on another when its `use crate::..`, `use super::..`, `use self::..` or
`use child::..` statements (or a `crate::`/`super::` path written inline) name an item that
the other file defines. The module tree comes from the `mod` statements, starting at each crate
root (src/lib.rs, src/main.rs, src/bin/*.rs). A name a module only re-exports (`pub use x::Y`)
is followed to the file that defines it, so a lib.rs that is a table of contents is not a hub
that every file imports from. A module's references into its own submodules are containment,
as its `mod` statements are, not imports: a parent may use its children and they may use what
it defines. Unit-test modules (`#[cfg(test)] mod x { .. }`) are left out: they consume their
file from above.

Usage: tests/import_cycles.py [crate_dir ...]   (default: every workspace member, plus the
firmware crate). Prints the cycles per crate; exit status 1 if there is one.
`tests/import_cycles.py --self-test` checks the checker on small made-up crates.
"""

import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXTRA_CRATES = ["classifier-core/firmware"]


def workspace_members():
    text = open(os.path.join(ROOT, "Cargo.toml"), encoding="utf-8").read()
    block = re.search(r"members\s*=\s*\[(.*?)\]", text, re.S)
    return re.findall(r'"([^"]+)"', block.group(1)) + EXTRA_CRATES


def strip(source):
    """Source without comments, string and char literals (kept as empty quotes)."""
    out, i, n = [], 0, len(source)
    while i < n:
        c = source[i]
        if source.startswith("//", i):
            j = source.find("\n", i)
            i = n if j < 0 else j
        elif source.startswith("/*", i):
            depth, i = 1, i + 2
            while i < n and depth:
                if source.startswith("/*", i):
                    depth, i = depth + 1, i + 2
                elif source.startswith("*/", i):
                    depth, i = depth - 1, i + 2
                else:
                    i += 1
        elif c == "r" and re.match(r'r#*"', source[i:]) and not (
            i and (source[i - 1].isalnum() or source[i - 1] == "_")
        ):
            hashes = re.match(r"r(#*)\"", source[i:]).group(1)
            end = source.find('"' + hashes, i + 2 + len(hashes))
            out.append('""')
            i = n if end < 0 else end + 1 + len(hashes)
        elif c == '"':
            i += 1
            while i < n and source[i] != '"':
                i += 2 if source[i] == "\\" else 1
            out.append('""')
            i += 1
        elif c == "'":
            m = re.match(r"'(\\.[^']*|[^\\'])'", source[i:])
            if m:
                out.append("' '")
                i += len(m.group(0))
            else:  # a lifetime
                out.append(c)
                i += 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def split_top(text, sep=","):
    parts, depth, cur = [], 0, []
    for c in text:
        if c == "{":
            depth += 1
        elif c == "}":
            depth -= 1
        if c == sep and depth == 0:
            parts.append("".join(cur))
            cur = []
        else:
            cur.append(c)
    parts.append("".join(cur))
    return [p.strip() for p in parts if p.strip()]


def expand_use(tree, prefix=()):
    """`a::{b::C, d}` -> [(a, b, C), (a, d)]; `self` inside braces names the prefix."""
    tree = re.sub(r"\s+as\s+[A-Za-z_][A-Za-z0-9_]*", "", tree)
    tree = re.sub(r"\s+", "", tree)
    brace = tree.find("{")
    if brace < 0:
        segs = [s for s in tree.split("::") if s]
        if segs and segs[-1] == "self":
            segs = segs[:-1]
        return [prefix + tuple(segs)]
    head = [s for s in tree[:brace].split("::") if s]
    inner = tree[brace + 1 : tree.rfind("}")]
    paths = []
    for part in split_top(inner):
        paths += expand_use(part, prefix + tuple(head))
    return paths


class Module:
    def __init__(self, path, file, parent):
        self.path = path  # tuple of module names from the crate root
        self.file = file  # the file the module's body is in
        self.parent = parent
        self.children = {}  # name -> Module
        self.reexports = {}  # name -> absolute path it re-exports
        self.uses = []  # absolute paths the module refers to


USE = re.compile(r"\b(pub(?:\([^)]*\))?\s+)?use\s+([^;]+);")
MOD = re.compile(r"\bmod\s+([A-Za-z_][A-Za-z0-9_]*)\s*([;{])")
CFG_TEST = re.compile(r"#\[cfg\(test\)\]\s*(?:#\[[^\]]*\]\s*)*(?:pub(?:\([^)]*\))?\s+)?$")
INLINE = re.compile(r"(?<![A-Za-z0-9_:])((?:crate|super|self)(?:::[A-Za-z_][A-Za-z0-9_]*)+)")


def matching_brace(text, open_at):
    depth = 0
    for i in range(open_at, len(text)):
        if text[i] == "{":
            depth += 1
        elif text[i] == "}":
            depth -= 1
            if depth == 0:
                return i
    return len(text)


def child_file(dir_of_children, name):
    for cand in (os.path.join(dir_of_children, name + ".rs"), os.path.join(dir_of_children, name, "mod.rs")):
        if os.path.exists(cand):
            return cand
    return None


def load(module, text, dir_of_children, modules):
    """Fill `module` from `text` (its body with comments stripped), recursing into children."""
    modules.append(module)
    # Inline modules (`mod tests { .. }`) are cut out and loaded as modules of the same file.
    body, pos = [], 0
    for m in MOD.finditer(text):
        if m.start() < pos:
            continue
        name = m.group(1)
        if m.group(2) == ";":
            body.append(text[pos : m.end()])
            pos = m.end()
            path = child_file(dir_of_children, name)
            if path is None:
                continue
            child = Module(module.path + (name,), path, module)
            module.children[name] = child
            sub_dir = os.path.dirname(path) if path.endswith("mod.rs") else os.path.join(dir_of_children, name)
            load(child, strip(open(path, encoding="utf-8").read()), sub_dir, modules)
        else:
            open_at = m.end() - 1
            close = matching_brace(text, open_at)
            body.append(text[pos : m.start()])
            pos = close + 1
            if CFG_TEST.search(text[max(0, m.start() - 200) : m.start()]):
                continue  # unit tests consume their file from above; they are not part of it
            child = Module(module.path + (name,), module.file, module)
            module.children[name] = child
            load(child, text[open_at + 1 : close], os.path.join(dir_of_children, name), modules)
    body.append(text[pos:])
    body = "".join(body)
    for m in USE.finditer(body):
        for path in expand_use(m.group(2)):
            if path and path[-1] != "*":
                name = path[-1]
            else:
                name = None
            absolute = resolve_relative(module, path)
            if absolute is None:
                continue
            if m.group(1) and name:
                module.reexports[name] = absolute
            module.uses.append(absolute)
    rest = USE.sub("", body)
    for m in INLINE.finditer(rest):
        absolute = resolve_relative(module, tuple(m.group(1).split("::")))
        if absolute is not None:
            module.uses.append(absolute)


def resolve_relative(module, path):
    """An absolute path (from the crate root) for a path written in `module`, or None when it
    names another crate."""
    if not path:
        return None
    base = module
    i = 0
    if path[0] == "crate":
        while base.parent is not None:
            base = base.parent
        i = 1
    elif path[0] in ("super", "self"):
        while i < len(path) and path[i] in ("super", "self"):
            if path[i] == "super":
                base = base.parent if base.parent is not None else base
            i += 1
    elif path[0] in module.children:
        pass  # `use child::X` (2018 paths relative to the current module)
    else:
        return None
    return base.path + tuple(path[i:])


def target_module(root, path, depth=0):
    """The module defining what `path` (absolute) names: follows modules, then re-exports."""
    node = root
    rest = list(path)
    while rest and rest[0] in node.children:
        node = node.children[rest.pop(0)]
    if rest and rest[0] != "*" and rest[0] in node.reexports and depth < 16:
        again = node.reexports[rest[0]]
        if again != node.path + (rest[0],):
            return target_module(root, again + tuple(rest[1:]), depth + 1)
    return node


def crate_graph(crate_dir, root_dir=ROOT):
    src = os.path.join(root_dir, crate_dir, "src")
    roots = [os.path.join(src, f) for f in ("lib.rs", "main.rs") if os.path.exists(os.path.join(src, f))]
    bin_dir = os.path.join(src, "bin")
    if os.path.isdir(bin_dir):
        roots += [os.path.join(bin_dir, f) for f in sorted(os.listdir(bin_dir)) if f.endswith(".rs")]
    edges = {}
    for root_file in roots:
        root = Module((), root_file, None)
        modules = []
        load(root, strip(open(root_file, encoding="utf-8").read()), os.path.dirname(root_file), modules)
        for module in modules:
            for used in module.uses:
                to = target_module(root, used)
                if to.path[: len(module.path)] == module.path:
                    continue  # itself or one of its own submodules: containment, like `mod`
                if to.file != module.file:
                    edges.setdefault(module.file, set()).add(to.file)
    return edges


def cycles(edges):
    """Strongly connected components of more than one file (Tarjan), each as a sorted list."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


SELF_TESTS = [
    # (files of src/, expected cycles as sorted file-name lists)
    ({"lib.rs": "mod a; mod b;", "a.rs": "use crate::b::B; pub struct A;",
      "b.rs": "use crate::a::A; pub struct B;"}, [["a.rs", "b.rs"]]),
    # Through a re-export of the root: still a -> b -> a.
    ({"lib.rs": "mod a; mod b; pub use b::B;", "a.rs": "use crate::B; pub struct A;",
      "b.rs": "use crate::a::{self, A};\n pub struct B;"}, [["a.rs", "b.rs"]]),
    # A sibling called by an inline path (monitor.rs -> crate::tui::run, tui.rs -> monitor).
    ({"lib.rs": "mod a; mod b;", "a.rs": "pub struct A; fn f() { crate::b::g(); }",
      "b.rs": "use super::a::A;\npub fn g() {}"}, [["a.rs", "b.rs"]]),
    # Deeper: a child of one module and a sibling of that module.
    ({"lib.rs": "mod p; mod q;", "p/mod.rs": "mod c; pub struct P;",
      "p/c.rs": "use crate::q::Q; pub struct C;", "q.rs": "use crate::p::P; pub struct Q;"},
     []),
    ({"lib.rs": "mod p; mod q;", "p/mod.rs": "pub mod c; pub struct P;",
      "p/c.rs": "use crate::q::Q; pub struct C;", "q.rs": "use crate::p::c::C; pub struct Q;"},
     [["p/c.rs", "q.rs"]]),
    # A parent using its child which uses the parent's type is containment, not a circle.
    ({"lib.rs": "mod p;", "p/mod.rs": "mod c; pub struct P; fn f() { c::g(); }",
      "p/c.rs": "use super::P;\npub fn g() {}"}, []),
    # A table of contents re-exporting its children, who share a parent's type: no cycle;
    # nor a unit-test module importing from above, nor a path inside a string or comment.
    ({"lib.rs": "mod a; mod b; pub use a::A; pub use b::B; pub struct Shared;",
      "a.rs": "use crate::Shared; pub struct A;",
      "b.rs": "use crate::A; // crate::b\n const S: &str = \"crate::b::B\"; pub struct B;\n"
              "#[cfg(test)]\nmod tests { use crate::b::B; }"}, []),
]


def self_test():
    import tempfile

    failures = 0
    for files, expected in SELF_TESTS:
        with tempfile.TemporaryDirectory() as tmp:
            for name, text in files.items():
                path = os.path.join(tmp, "c", "src", name)
                os.makedirs(os.path.dirname(path), exist_ok=True)
                with open(path, "w", encoding="utf-8") as f:
                    f.write(text)
            src = os.path.join(tmp, "c", "src")
            found = [sorted(os.path.relpath(f, src) for f in comp) for comp in cycles(crate_graph("c", tmp))]
            if found != expected:
                failures += 1
                print(f"self-test: expected {expected}, found {found} in {files}")
    print(f"self-test: {len(SELF_TESTS) - failures} of {len(SELF_TESTS)} cases right")
    return 1 if failures else 0


def main(argv):
    if argv[1:] == ["--self-test"]:
        return self_test()
    crates = argv[1:] or workspace_members()
    found = False
    for crate_dir in crates:
        edges = crate_graph(crate_dir)
        comps = cycles(edges)
        if not comps:
            print(f"{crate_dir}: no import cycle")
            continue
        found = True
        for comp in comps:
            rel = [os.path.relpath(f, os.path.join(ROOT, crate_dir)) for f in comp]
            print(f"{crate_dir}: import cycle between {', '.join(rel)}")
            for f in comp:
                for t in sorted(edges.get(f, ())):
                    if t in comp:
                        print(
                            f"    {os.path.relpath(f, os.path.join(ROOT, crate_dir))}"
                            f" -> {os.path.relpath(t, os.path.join(ROOT, crate_dir))}"
                        )
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
