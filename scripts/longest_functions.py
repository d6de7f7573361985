#!/usr/bin/env python3
"""The longest functions in homeward's product code (everything but tests/ and build output).

Lists function bodies by line count, longest first; with --limit N it exits 1 when any is
longer than N lines, naming each. A function is a brace-enclosed body whose header (the text
since the previous ';', '{' or '}') ends in a parameter list, opened at namespace or class scope;
lambdas and local classes count toward the function that holds them. Comments and string
literals are blanked first so that braces inside them do not count.
"""
import argparse
import pathlib
import re
import sys

PRODUCT_DIRS = ["camera", "common", "control_rt", "drivers", "flightlog", "gcs", "hil", "ipc", "perception"]
SOURCE_SUFFIXES = {".cpp", ".hpp", ".h", ".cc"}
SCOPE_KEYWORDS = re.compile(r"\b(namespace|class|struct|union|enum)\b")
CONTROL_KEYWORDS = re.compile(r"^\s*(if|for|while|switch|catch|do|else)\b")


def blank_comments_and_strings(text):
    """Replaces comments and string/char literals by spaces, keeping the newlines."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(]*)\(', text[i:])
            end = text.find(")" + m.group(1) + '"', i) if m else -1
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(re.sub(r"[^\n]", " ", text[i:j + 1]))
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def functions(path):
    """Yields (name, first line, line count) for each function body in one file."""
    text = blank_comments_and_strings(path.read_text(errors="replace"))
    stack = []  # 'scope' (namespace, class, extern) or 'body' (function) or 'block'
    header_start = 0
    starts = {}
    for i, c in enumerate(text):
        if c in ";":
            header_start = i + 1
        elif c == "{":
            header = text[header_start:i]
            inside_body = "body" in stack
            kind = "block"
            if not inside_body:
                flat = " ".join(header.split())
                if SCOPE_KEYWORDS.search(flat.split("(")[0]) or flat.startswith("extern"):
                    kind = "scope"
                elif re.search(r"\)\s*(const|noexcept|override|final|->[^{]*|\s)*$", flat) \
                        and not CONTROL_KEYWORDS.match(flat) and "=" not in flat.split("(")[0]:
                    kind = "body"
                elif re.search(r"\)\s*:\s*.*\)$", flat):  # constructor with initialisers
                    kind = "body"
                elif not flat or flat.endswith(("=", ",")):
                    kind = "block"
                else:
                    kind = "scope"
            stack.append(kind)
            if kind == "body":
                name = re.search(r"([~\w:<>]+)\s*\(", header)
                starts[len(stack)] = (name.group(1) if name else "?",
                                      text.count("\n", 0, header_start) + 1 +
                                      len(header) - len(header.lstrip("\n")) -
                                      0, text.count("\n", 0, i) + 1)
            header_start = i + 1
        elif c == "}":
            if stack:
                if stack[-1] == "body" and len(stack) in starts:
                    name, _, open_line = starts.pop(len(stack))
                    yield name, open_line, text.count("\n", 0, i) + 1 - open_line + 1
                stack.pop()
            header_start = i + 1


def product_files(root):
    for d in PRODUCT_DIRS:
        base = root / d
        if base.is_dir():
            for p in sorted(base.rglob("*")):
                if p.suffix in SOURCE_SUFFIXES and p.is_file():
                    yield p


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=pathlib.Path(__file__).resolve().parent.parent, type=pathlib.Path)
    ap.add_argument("--top", type=int, default=15, help="how many to list")
    ap.add_argument("--limit", type=int, help="fail when a function has more lines than this")
    args = ap.parse_args()
    found = []
    for p in product_files(args.root):
        for name, line, count in functions(p):
            found.append((count, f"{p.relative_to(args.root)}:{line}", name))
    found.sort(reverse=True)
    for count, where, name in found[: args.top]:
        print(f"{count:5d}  {where}  {name}")
    if args.limit is not None:
        over = [f for f in found if f[0] > args.limit]
        if over:
            print(f"{len(over)} function(s) longer than {args.limit} lines:", file=sys.stderr)
            for count, where, name in over:
                print(f"  {where} {name}: {count} lines", file=sys.stderr)
            return 1
        print(f"every function of {len(found)} is at most {args.limit} lines")
    return 0


if __name__ == "__main__":
    sys.exit(main())
