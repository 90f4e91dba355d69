#!/usr/bin/env python3
"""Issue 39's size criterion: lines of code of every file of engine/src and samples/src and of
every function in them (blank lines, comments and `#[cfg(test)] mod tests` blocks aside; braces
inside strings, characters and comments do not count as blocks). Prints the files over 700 and
the functions over 120 (none: two empty lists), then the largest of each.

    python3 docs/sizes.py
"""
import os
import re


def strip(text):
    """The source with string and character literals emptied and comments removed, line for
    line (so that braces are only the code's)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
            continue
        if text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append("\n" * text.count("\n", i, j))
            i = j
            continue
        m = re.match(r'r(#*)"', text[i:]) if c == "r" and (i == 0 or not text[i - 1].isalnum() and text[i - 1] != "_") else None
        if m:
            end = '"' + m.group(1)
            j = text.find(end, i + len(m.group(0)))
            j = n if j < 0 else j + len(end)
            out.append('""' + "\n" * text.count("\n", i, j))
            i = j
            continue
        if c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append('""' + "\n" * text.count("\n", i, j))
            i = j + 1
            continue
        if c == "'":
            m = re.match(r"'(\\.|\\u\{[0-9a-fA-F]+\}|[^\\'])'", text[i:])
            if m:
                out.append("' '")
                i += len(m.group(0))
                continue
        out.append(c)
        i += 1
    return "".join(out)


def code(path):
    """The file's lines of code, stripped, test modules aside."""
    lines = strip(open(path).read()).split("\n")
    out, i = [], 0
    while i < len(lines):
        if lines[i].strip() == "#[cfg(test)]" and i + 1 < len(lines) and re.match(r"\s*(pub(\(\w+\))? )?mod tests", lines[i + 1]):
            depth, j, started = 0, i + 1, False
            while j < len(lines):
                depth += lines[j].count("{") - lines[j].count("}")
                started |= "{" in lines[j]
                if started and depth <= 0:
                    break
                j += 1
            i = j + 1
            continue
        out.append(lines[i])
        i += 1
    return out


def functions(lines):
    """(lines of code, name) of every function, its signature included: the body is the block
    that opens after the parameter list closes (a pattern's braces in the parameters are not
    the body)."""
    res = []
    for i, line in enumerate(lines):
        m = re.match(r"\s*(pub(\([\w:]+\))? )?(const )?(unsafe )?fn (\w+)", line)
        if not m:
            continue
        parens, params_done, depth, body = 0, False, 0, False
        j, count, done = i, 0, False
        while j < len(lines) and not done:
            if lines[j].strip():
                count += 1
            for ch in lines[j][m.end() if j == i else 0:]:
                if not body:
                    if ch == "(":
                        parens += 1
                    elif ch == ")":
                        parens -= 1
                        params_done |= parens == 0
                    elif ch == ";" and params_done and parens == 0:
                        done = True  # a declaration without a body
                        break
                    elif ch == "{" and params_done and parens == 0:
                        body, depth = True, 1
                elif ch == "{":
                    depth += 1
                elif ch == "}":
                    depth -= 1
                    if depth == 0:
                        done = True
                        break
            j += 1
        res.append((count, m.group(5)))
    return res


files, funcs = [], []
for root in ["engine/src", "samples/src"]:
    for d, _, fs in os.walk(root):
        for f in fs:
            if f.endswith(".rs"):
                p = os.path.join(d, f)
                lines = code(p)
                files.append((sum(1 for l in lines if l.strip()), p))
                funcs.extend((n, p, name) for n, name in functions(lines))
print(sorted((f for f in files if f[0] > 700), reverse=True))
print(sorted((f for f in funcs if f[0] > 120), reverse=True))
print("largest file:", max(files))
print("largest function:", max(funcs))
