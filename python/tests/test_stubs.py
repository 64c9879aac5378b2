"""The stubs (`clfcert/_clfcert.pyi`) name exactly what the native module exports."""

import ast
import pathlib

import clfcert
from clfcert import _clfcert

STUB = pathlib.Path(__file__).resolve().parents[1] / "clfcert" / "_clfcert.pyi"


def test_the_stubs_name_every_export_and_nothing_else():
    tree = ast.parse(STUB.read_text())
    stubbed = {
        n.name for n in tree.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))
    } | {
        t.id
        for n in tree.body
        if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)
        for t in [n.target]
    }
    exported = {n for n in dir(_clfcert) if not n.startswith("_")} | {"__version__"}
    aliases = {"PathLike", "Source", "Range", "Verdict", "Controller"}
    assert exported - stubbed == set(), exported - stubbed
    assert stubbed - exported - aliases == set(), stubbed - exported - aliases
    assert set(clfcert.__all__) == exported


def test_the_stubbed_methods_exist():
    tree = ast.parse(STUB.read_text())
    for cls in (n for n in tree.body if isinstance(n, ast.ClassDef)):
        obj = getattr(_clfcert, cls.name)
        for item in cls.body:
            if isinstance(item, ast.FunctionDef) and not item.name.startswith("__"):
                assert hasattr(obj, item.name), f"{cls.name}.{item.name}"
