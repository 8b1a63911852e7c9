#!/usr/bin/env python3
"""Every Markdown file the repository cites exists in it.

The code, the docs and the tests cite documents by path (`docs/SAFETY.md`,
`../ARCHITECTURE.md`, `README.md`): a cited file that is not in the repository is a
reference a reader cannot follow. This reads every file git tracks and finds each
`*.md` path in it. A path with a directory must exist relative to the citing file or to
the repository's root; a bare file name must be the name of some tracked file.

    tools/check-md-refs.py [--self-test]

Exit 1, naming each file, line and citation, when one does not resolve.
"""

import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

# A path ending in .md, not part of a longer word or URL path on its left.
CITATION = re.compile(r"(?<![\w/.:@-])((?:\.{1,2}/)*[\w.-]+(?:/[\w.-]+)*\.md)\b")

# Citations that stay although their files are not in the repository, each with why.
KEPT = {
    # sqlx checksums every applied migration: editing this comment would make every
    # existing run database refuse to open.
    ("migrations/0001_recorder.sql", "DESIGN.md"),
}

# Markdown files the programs write (into an output directory), named where they are
# written and described: outputs, not citations of documents.
WRITTEN = {
    "results.md",  # `feedtrack experiment paper --out DIR`
    "stability.md",  # `feedtrack experiment stability --out DIR`
}

SELF = "tools/check-md-refs.py"


def tracked(root):
    out = subprocess.run(["git", "-C", str(root), "ls-files", "-z"], check=True,
                         capture_output=True).stdout
    return [p for p in out.decode().split("\0") if p]


def inside(root, path):
    """Whether `path` exists and lies in the repository (`../x.md` from the root does not)."""
    resolved = Path(os.path.normpath(path))
    return resolved.exists() and resolved.is_relative_to(root)


def problems(root):
    files = tracked(root)
    names = {Path(f).name for f in files}
    found = []
    for rel in files:
        path = root / rel
        # This file's names are its self-test's fixtures, not citations.
        if not path.is_file() or rel == SELF:
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        for lineno, line in enumerate(text.splitlines(), 1):
            for m in CITATION.finditer(line):
                cited = m.group(1)
                if (rel, cited) in KEPT or cited in WRITTEN:
                    continue
                if "/" not in cited:
                    ok = cited in names
                else:
                    ok = any(inside(root, base / cited) for base in (path.parent, root))
                if not ok:
                    found.append(f"{rel}:{lineno}: cites {cited}, which is not in the repository")
    return found


def self_test():
    with tempfile.TemporaryDirectory() as d:
        root = Path(d).resolve() / "repo"
        root.mkdir()
        subprocess.run(["git", "init", "-q", str(root)], check=True)
        (root / "docs").mkdir()
        (root / "docs/A.md").write_text("See [B](B.md) and ../README.md.\n")
        (root / "docs/B.md").write_text("Back to docs/A.md.\n")
        (root / "README.md").write_text("Read docs/A.md and ARCHITECTURE.md.\n")
        (root / "main.rs").write_text("// see docs/SAFETY.md and https://x.org/y/NOTES.md\n")
        (root / "outside.md").write_text("The notes beside the repository: ../notes/DESIGN.md\n")
        (root.parent / "notes").mkdir()
        (root.parent / "notes/DESIGN.md").write_text("outside\n")
        subprocess.run(["git", "-C", str(root), "add", "-A"], check=True)
        got = problems(root)
        want = [
            "README.md:1: cites ARCHITECTURE.md, which is not in the repository",
            "main.rs:1: cites docs/SAFETY.md, which is not in the repository",
            "outside.md:1: cites ../notes/DESIGN.md, which is not in the repository",
        ]
        if got != want:
            print("check-md-refs self-test failed:\n  got  " + "\n       ".join(got)
                  + "\n  want " + "\n       ".join(want))
            return 1
    print("check-md-refs self-test: a missing bare name and a missing path are found, "
          "a file beside the repository is not in it; relative and root paths, links and URLs resolve")
    return 0


def main():
    if "--self-test" in sys.argv[1:]:
        if self_test():
            return 1
    root = Path(__file__).resolve().parent.parent
    found = problems(root)
    for p in found:
        print(p)
    if found:
        print(f"check-md-refs: {len(found)} citation(s) of Markdown files not in the repository")
        return 1
    print("check-md-refs: every cited Markdown file is in the repository")
    return 0


if __name__ == "__main__":
    sys.exit(main())
