"""The type stubs (lateral_line/__init__.pyi) describe the module as it is: the same public
names, the same parameters (names, kinds, defaults) and the same members of each class, so an
editor's completion and help are right."""

import ast
import inspect
from pathlib import Path

import lateral_line as ll

STUB = ast.parse((Path(ll.__file__).with_name("__init__.pyi")).read_text())
DEFS = {n.name: n for n in STUB.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}


def stub_params(fn: ast.FunctionDef) -> list:
    a = fn.args
    positional = a.posonlyargs + a.args
    defaults = [None] * (len(positional) - len(a.defaults)) + a.defaults
    out = [(p.arg, "POSITIONAL_OR_KEYWORD", d) for p, d in zip(positional, defaults)]
    out += [(p.arg, "KEYWORD_ONLY", d) for p, d in zip(a.kwonlyargs, a.kw_defaults)]
    return [(name, kind, None if d is None else ast.literal_eval(d)) for name, kind, d in out]


def runtime_params(fn) -> list:
    out = []
    for p in inspect.signature(fn).parameters.values():
        default = None if p.default is inspect.Parameter.empty else p.default
        out.append((p.name, p.kind.name, default))
    return out


def test_every_public_name_is_in_the_stub():
    stubbed = set(DEFS) | {t.id for n in STUB.body if isinstance(n, ast.AnnAssign)
                           for t in [n.target]}
    assert stubbed == set(ll.__all__)


def test_functions_take_the_stubs_parameters():
    for name in ("signal", "channel_names", "regime", "dataset", "classify", "classify_array",
                 "subscribe"):
        assert runtime_params(getattr(ll, name)) == stub_params(DEFS[name]), name


def test_classes_have_the_stubs_members():
    for name in ("Library", "Record", "ArrayRecord", "LiveResult", "Subscription"):
        members = {n.name for n in DEFS[name].body if isinstance(n, ast.FunctionDef)}
        public = {m for m in dir(getattr(ll, name)) if not m.startswith("_")}
        assert public == {m for m in members if not m.startswith("_")}, name
        for n in DEFS[name].body:
            if isinstance(n, ast.FunctionDef) and not n.name.startswith("_"):
                assert ast.get_docstring(n), f"{name}.{n.name} has no docstring"
