"""The examples in the docstrings run and give what they say."""

import doctest

import numpy as np
import pytest

import redres


def test_docstring_examples():
    finder = doctest.DocTestFinder()
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    globs = {"np": np, "redres": redres}
    tests = finder.find(redres, "redres", globs=globs)
    for obj in [redres.Arm, redres.Plan, redres.Config, redres.OnlineResolver, redres.plan,
                redres.plan_toml]:
        tests += finder.find(obj, obj.__name__, module=False, globs=globs)
    examples = 0
    for t in tests:
        runner.run(t)
        examples += len(t.examples)
    result = runner.summarize(verbose=False)
    assert result.failed == 0
    assert examples >= 20, examples


def test_public_names_have_docs():
    for name in redres.__all__:
        obj = getattr(redres, name)
        if callable(obj):
            assert obj.__doc__, name
    for name in ["fk", "jacobian", "manipulability", "ik", "ik_all", "ik_batch", "feasible_phi",
                 "singular_phis", "singular_set", "recover", "branches", "urdf", "from_toml", "pose"]:
        assert getattr(redres.Arm, name).__doc__, name


def test_stubs_cover_the_runtime():
    """Every public name of the compiled module and of its classes is in the .pyi stubs."""
    import ast
    import pathlib

    import redres._redres as ext

    stub = pathlib.Path(ext.__file__).with_name("_redres.pyi")
    tree = ast.parse(stub.read_text())
    top = {n.name for n in tree.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))}
    top |= {t.id for n in tree.body if isinstance(n, ast.AnnAssign) for t in [n.target]}
    classes = {n.name: {m.name for m in n.body if isinstance(m, ast.FunctionDef)}
               for n in tree.body if isinstance(n, ast.ClassDef)}
    public = {k for k in dir(ext) if not k.startswith("_")} | {"__version__"}
    assert public <= top, public - top
    for cls in ["Arm", "Plan", "Config", "OnlineResolver"]:
        members = {k for k in dir(getattr(ext, cls)) if not k.startswith("_")}
        assert members <= classes[cls], (cls, members - classes[cls])


@pytest.mark.parametrize("readme", ["python/README.md", "README.md"])
def test_readme_example_runs(tmp_path, monkeypatch, readme):
    """The Python block of python/README.md and of README.md's Python section runs as
    written (from a directory with configs/)."""
    import re

    from conftest import REPO

    text = (REPO / readme).read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) == 1
    (tmp_path / "configs").symlink_to(REPO / "configs")
    monkeypatch.chdir(tmp_path)
    scope = {}
    exec(compile(blocks[0], readme, "exec"), scope)
    assert (tmp_path / "out" / "case3" / "trajectory.csv").is_file()
    # The numpy plan and the stream ran, with the shapes the comments say.
    assert scope["p"].q.shape == (201, 7) and scope["q"].shape == (41, 7)
