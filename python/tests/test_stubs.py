"""reach.pyi names every public class, method and property of the module, and the module
has every name the stubs promise."""

import ast
import pathlib

import reach

STUBS = pathlib.Path(__file__).parents[1] / "reach.pyi"


def stub_names():
    tree = ast.parse(STUBS.read_text())
    classes = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            classes[node.name] = {
                n.name for n in node.body if isinstance(n, ast.FunctionDef) and not n.name.startswith("_")
            }
    return classes


def test_stubs_match_the_module():
    stubs = stub_names()
    public = {n for n in dir(reach) if not n.startswith("_")}
    assert set(stubs) == public - {"reach"}, "classes"
    for name, members in stubs.items():
        cls = getattr(reach, name)
        assert cls.__doc__, name
        actual = {m for m in vars(cls) if not m.startswith("_")}
        if not issubclass(cls, BaseException):
            assert members == actual, name
