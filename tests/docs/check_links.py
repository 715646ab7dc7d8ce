"""Every relative link in the repository's Markdown (README.md, docs/ and the .md files beside the
code) resolves to a file or folder inside the repository: a moved or renamed page fails here.

    python3 tests/docs/check_links.py <repository root>
"""
import pathlib
import re
import sys

LINK = re.compile(r"\]\(([^)\s]+)\)")
SKIP = ("node_modules", "build", ".git")


def main(root):
    root = pathlib.Path(root).resolve()
    bad, count = [], 0
    for doc in sorted(root.rglob("*.md")):
        rel = doc.relative_to(root)
        if any(part in SKIP or part.startswith("build") for part in rel.parts[:-1]):
            continue
        for target in LINK.findall(doc.read_text(encoding="utf-8")):
            if re.match(r"^(https?:|mailto:|#)", target):
                continue
            count += 1
            path = (doc.parent / target.split("#", 1)[0]).resolve()
            if root not in path.parents and path != root:
                bad.append(f"{rel}: {target} leaves the repository")
            elif not path.exists():
                bad.append(f"{rel}: {target} does not exist")
    for b in bad:
        print(b)
    print(f"{count} relative links checked, {len(bad)} broken")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "."))
