"""The examples in the docstrings run and give what they say."""

import doctest

import numpy as np

import redres


def test_docstring_examples():
    finder = doctest.DocTestFinder()
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    globs = {"np": np, "redres": redres}
    tests = finder.find(redres, "redres", globs=globs)
    for obj in [redres.Arm, redres.Plan, redres.plan, redres.plan_toml]:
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
