# SPDX-License-Identifier: BSD-3-Clause
# Copyright Contributors to the Ruga Project.
"""The README stays a place to start (about 12 KB at most) and every relative link in it and in docs/ resolves
to a file of the checkout (anchors aside); the docs index lists every page of docs/."""

from __future__ import annotations

import glob
import os
import re

from clihelp import REPO

LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def _pages() -> list[str]:
    return [os.path.join(REPO, "README.md")] + sorted(glob.glob(os.path.join(REPO, "docs", "**", "*.md"), recursive=True))


def test_readme_is_a_place_to_start():
    size = os.path.getsize(os.path.join(REPO, "README.md"))
    assert size <= 12 * 1024, f"README.md is {size / 1024:.1f} KB (at most 12 KB: move reference material to docs/)"


def test_every_relative_link_resolves():
    broken = []
    for page in _pages():
        text = open(page, encoding="utf-8").read()
        for target in LINK.findall(text):
            if re.match(r"^(https?:|mailto:|#)", target):
                continue
            path = os.path.normpath(os.path.join(os.path.dirname(page), target.split("#", 1)[0]))
            if not os.path.exists(path):
                broken.append(f"{os.path.relpath(page, REPO)}: {target}")
    assert not broken, "links to missing files:\n" + "\n".join(broken)


def test_the_index_lists_every_page():
    index = open(os.path.join(REPO, "docs", "README.md"), encoding="utf-8").read()
    listed = {os.path.normpath(t.split("#", 1)[0]) for t in LINK.findall(index)}
    pages = {os.path.relpath(p, os.path.join(REPO, "docs")) for p in _pages()[1:]} - {"README.md"}
    assert not pages - listed, f"docs/README.md does not list {sorted(pages - listed)}"
