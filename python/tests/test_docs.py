"""The Python sessions pasted in README.md and docs/python.md (```python blocks of `>>>` lines)
rerun with doctest: their printed output is what the module prints."""

import doctest
import re

import pytest
from conftest import ROOT

DOCS = ["README.md", "docs/python.md"]


def sessions():
    for doc in DOCS:
        text = (ROOT / doc).read_text()
        for i, m in enumerate(re.finditer(r"^```python\n(.*?)^```", text, re.M | re.S)):
            if ">>> " in m.group(1):
                yield pytest.param(doc, m.group(1), id=f"{doc}#{i}")


@pytest.mark.parametrize("doc,session", list(sessions()))
def test_pasted_python_session_reruns(doc, session):
    test = doctest.DocTestParser().get_doctest(session, {}, doc, doc, 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    runner.run(test)
    assert runner.failures == 0, f"{doc}: {runner.failures} of {runner.tries} examples differ"
