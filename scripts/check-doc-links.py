#!/usr/bin/env python3
"""Check that every citation of the design documents resolves.

Usage: scripts/check-doc-links.py [REPO_ROOT]   (default: this script's parent's parent)

Scans every text file tracked by git (``git ls-files``) for references to a
Markdown file in the top-level docs folder, written as the folder name, a
slash, the file name and ``.md``, optionally followed by ``#anchor``. Inside
docs/ itself, relative Markdown links such as ``](em.md#batch-em)`` and
``](#identifiability)`` are checked too. A reference is broken when the file
is not there, or when no heading of it (nor an HTML ``id``/``name`` attribute)
produces that anchor under GitHub's rules: lower-case, punctuation removed,
spaces turned into hyphens, ``-1``, ``-2`` … appended to repeated headings.

The design documents must stand on their own, so a tracked file that mentions
the private reading room (its design page or its folder, spelled as in the
constants below) fails the check as well.

Prints one line per problem, ``FILE:LINE: REFERENCE: no such file`` or
``...: no such heading``, and exits 1; otherwise prints a one-line summary
("N links to M documents, all resolve") and exits 0.
Python 3 standard library only.
"""

import os
import re
import subprocess
import sys
import unicodedata

# Spelled in two parts so that this file does not trip its own check.
FORBIDDEN = ("DESIGN" + ".md", ".." + "/shared")

REF = re.compile(r"(?<![A-Za-z0-9_-])docs/([A-Za-z0-9_-]+\.md)(#[A-Za-z0-9_%\-\u00C0-\uFFFF]+)?")
# Relative links inside docs/: ](name.md#anchor) or ](#anchor)
REL = re.compile(r"\]\(((?:\./)?([A-Za-z0-9_-]+\.md))?(#[^)\s]+)?\)")
ATX = re.compile(r"^ {0,3}(#{1,6})[ \t]+(.*?)[ \t]*#*[ \t]*$")
SETEXT = re.compile(r"^ {0,3}(=+|-+)[ \t]*$")
FENCE = re.compile(r"^ {0,3}(`{3,}|~{3,})")
HTML_ID = re.compile(r"""<[^>]*\b(?:id|name)\s*=\s*["']([^"']+)["']""")


def slug(text):
    """GitHub's heading anchor (github-slugger): the rendered text lower-cased,
    every character that is not a letter, digit, mark, connector (_), hyphen or
    space removed, spaces replaced by hyphens."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", text)  # links and images: their text
    text = re.sub(r"<[^>]+>", "", text)  # inline HTML tags
    out = []
    for ch in text.strip().lower():
        cat = unicodedata.category(ch)
        if ch in "-_ " or cat[0] in "LNM":
            out.append("-" if ch == " " else ch)
    return "".join(out)


def anchors_of(path):
    """All anchors a Markdown file defines, or None if it cannot be read."""
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except (OSError, UnicodeDecodeError):
        return None
    seen = {}
    result = set()
    fence = None
    prev = None  # previous line, a setext heading candidate

    def add(heading):
        base = slug(heading)
        n = seen.get(base, 0)
        seen[base] = n + 1
        result.add(base if n == 0 else f"{base}-{n}")

    for line in lines:
        m = FENCE.match(line)
        if fence:
            if m and m.group(1)[0] == fence[0] and len(m.group(1)) >= len(fence):
                fence = None
            prev = None
            continue
        if m:
            fence = m.group(1)
            prev = None
            continue
        for hid in HTML_ID.findall(line):
            result.add(hid)
        a = ATX.match(line)
        if a:
            add(a.group(2))
            prev = None
            continue
        if prev is not None and prev.strip() and SETEXT.match(line) and not line.startswith("    "):
            add(prev)
            prev = None
            continue
        prev = line
    return result


def tracked_files(root):
    out = subprocess.run(["git", "-C", root, "ls-files", "-z"], check=True, capture_output=True).stdout
    return [p for p in out.decode("utf-8", "surrogateescape").split("\0") if p]


def main(argv):
    root = os.path.abspath(argv[1] if len(argv) > 1 else os.path.join(os.path.dirname(__file__), os.pardir))
    cache = {}

    def resolve(doc, anchor):
        """'' when the reference resolves, else the reason."""
        path = os.path.join(root, "docs", doc)
        if doc not in cache:
            cache[doc] = anchors_of(path) if os.path.isfile(path) else None
        if cache[doc] is None:
            return "no such file"
        if anchor and anchor[1:] not in cache[doc]:
            return "no such heading"
        return ""

    problems = []
    links = 0
    docs_cited = set()
    for rel in tracked_files(root):
        path = os.path.join(root, rel)
        try:
            with open(path, "rb") as f:
                data = f.read()
        except OSError:
            continue
        if b"\0" in data:
            continue  # binary (golden files, images, data)
        text = data.decode("utf-8", "replace")
        in_docs = rel.startswith("docs/") and rel.endswith(".md")
        for lineno, line in enumerate(text.splitlines(), 1):
            for word in FORBIDDEN:
                if word in line:
                    problems.append(f"{rel}:{lineno}: mentions {word}: the docs must not refer to it")
            refs = [(m.group(1), m.group(2) or "") for m in REF.finditer(line)]
            if in_docs:
                for m in REL.finditer(line):
                    if m.group(1) is None and m.group(3) is None:
                        continue
                    doc = m.group(2) or os.path.basename(rel)
                    refs.append((doc, m.group(3) or ""))
            for doc, anchor in refs:
                links += 1
                docs_cited.add(doc)
                why = resolve(doc, anchor)
                if why:
                    problems.append(f"{rel}:{lineno}: docs/{doc}{anchor}: {why}")
    if problems:
        print("\n".join(problems))
        return 1
    print(f"{links} links to {len(docs_cited)} documents, all resolve")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
