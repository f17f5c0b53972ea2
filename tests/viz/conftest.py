"""Shared helpers of the figure tests: find the lines a figure drew, by gid, label or prefix."""

from __future__ import annotations

import pytest


def find_lines(fig, *, gid=None, label=None, prefix=None):
    out = []
    for ax in fig.axes:
        for line in ax.get_lines():
            lab = line.get_label() or ""
            if ((gid is not None and line.get_gid() == gid)
                    or (label is not None and lab == label)
                    or (prefix is not None and lab.startswith(prefix))):
                out.append(line)
    return out


def find_one(fig, **kw):
    found = find_lines(fig, **kw)
    assert len(found) == 1, f"expected one line for {kw}, found {len(found)}"
    return found[0]


@pytest.fixture(name="find_lines", scope="session")
def _find_lines_fixture():
    """``find_lines(fig, gid=..., label=..., prefix=...)``: the matching lines of a figure."""
    return find_lines


@pytest.fixture(name="find_one", scope="session")
def _find_one_fixture():
    """``find_one(fig, ...)``: the one matching line (an assertion error otherwise)."""
    return find_one
