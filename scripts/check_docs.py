#!/usr/bin/env python3
"""Checks the docs as a manual: every relative link and image of README.md, docs/*.md and
docs/experiments/*.md names a file that exists, and no heading is titled by when its work
was done (a session); a date and a commit say when (docs/experiments/).

    python3 scripts/check_docs.py [ROOT]      # ROOT: the repository (default: this script's)

Prints one line per problem, FILE:LINE: what, and exits 1 if there is any."""
import glob
import os
import re
import sys

# [text](target) and ![alt](target); the target stops at whitespace, ')' or '#'.
LINK = re.compile(r"\]\(([^)\s#]+)(?:#[^)]*)?\)")
SESSION_HEADING = re.compile(r"^#+ .*\bsessions?\b", re.IGNORECASE)


def doc_files(root):
    files = [os.path.join(root, "README.md")]
    files += sorted(glob.glob(os.path.join(root, "docs", "*.md")))
    files += sorted(glob.glob(os.path.join(root, "docs", "experiments", "*.md")))
    return [f for f in files if os.path.isfile(f)]


def problems_of(path):
    """The problems of one markdown file, as (line number, message)."""
    out = []
    folder = os.path.dirname(path)
    in_code = False
    with open(path, encoding="utf-8") as f:
        for number, line in enumerate(f, 1):
            if line.startswith("```"):
                in_code = not in_code
                continue
            if in_code:
                continue
            if SESSION_HEADING.match(line):
                out.append((number, "heading titled by a session: " + line.strip()))
            for m in LINK.finditer(line):
                target = m.group(1)
                if re.match(r"^[a-z]+:", target):  # http:, https:, mailto:
                    continue
                if not os.path.exists(os.path.normpath(os.path.join(folder, target))):
                    out.append((number, "link to a missing file: " + target))
    return out


def main(argv):
    root = argv[1] if len(argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    count = 0
    for path in doc_files(root):
        for number, message in problems_of(path):
            print("%s:%d: %s" % (os.path.relpath(path, root), number, message))
            count += 1
    return 1 if count else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
