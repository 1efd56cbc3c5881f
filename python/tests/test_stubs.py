"""The type stubs describe the compiled module: same names, same methods, docstrings."""

import ast
import inspect
import pathlib

import modevo
from modevo import _modevo

STUBS = pathlib.Path(modevo.__file__).with_name("_modevo.pyi")


def stub_names():
    tree = ast.parse(STUBS.read_text())
    names, members = set(), {}
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            names.add(node.name)
            if isinstance(node, ast.ClassDef):
                members[node.name] = {
                    n.name for n in node.body if isinstance(n, ast.FunctionDef) and not n.name.startswith("__")
                }
        elif isinstance(node, ast.AnnAssign):
            names.add(node.target.id)
    return names, members


def test_stubs_match_the_module():
    names, members = stub_names()
    public = {n for n in dir(_modevo) if not n.startswith("_")} | {"__version__"}
    assert names == public
    for cls, stubbed in members.items():
        obj = getattr(_modevo, cls)
        if issubclass(obj, Exception):
            continue
        real = {n for n, _ in inspect.getmembers(obj) if not n.startswith("_")}
        assert stubbed == real, cls


def test_everything_public_has_a_docstring():
    for name in modevo.__all__:
        obj = getattr(modevo, name)
        if isinstance(obj, str):
            continue
        assert inspect.getdoc(obj), name
        if inspect.isclass(obj) and not issubclass(obj, Exception):
            for n, m in inspect.getmembers(obj):
                if not n.startswith("_"):
                    assert inspect.getdoc(m), f"{name}.{n}"
