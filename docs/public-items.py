#!/usr/bin/env python3
"""Counts the engine's reachable public items, from rustdoc's JSON (nightly):

    CARGO_TARGET_DIR=/tmp/doctarget cargo +nightly rustdoc -p anisophong --lib -- \
        -Zunstable-options --output-format json
    python3 docs/public-items.py /tmp/doctarget/doc/anisophong.json

(add `--features eval` to the rustdoc command for the count with the CPU evaluation).

An item counts where a caller outside the crate can name it: walked from the crate root
through public modules and re-exports, into the public fields and variants of the types
found and their inherent impls' public functions and constants (trait impls and the
re-exported crates ash, glam and gpu_allocator aside).
"""
import json
import sys
from collections import Counter

doc = json.load(open(sys.argv[1]))
index = doc["index"]
root = doc["root"]
seen = set()
count = Counter()
by_module = Counter()
by_type = Counter()


def kind(item):
    return next(iter(item["inner"]))


def visit(id_, module, owner=None):
    id_ = str(id_)
    if id_ in seen or id_ not in index:
        return
    item = index[id_]
    if item.get("crate_id") != 0:
        return
    seen.add(id_)
    k = kind(item)
    inner = item["inner"][k]
    if k == "use":
        if inner.get("id") is not None:
            visit(inner["id"], module)
        return
    if k == "impl":
        if inner.get("trait") is None:
            for i in inner["items"]:
                if index.get(str(i), {}).get("visibility") == "public":
                    visit(i, module, owner)
        return
    if k == "module":
        name = item.get("name") or "crate"
        module = name if module is None else module + "::" + name
        for i in inner["items"]:
            visit(i, module)
        count["module"] += 1
        return
    count[k] += 1
    by_module[module] += 1
    if k in ("struct", "enum"):
        owner = module + "::" + item["name"]
    if owner:
        by_type[owner] += 1
    if k == "struct":
        kind_ = inner["kind"]
        fields = kind_.get("plain", {}).get("fields", []) if isinstance(kind_, dict) else []
        if isinstance(kind_, dict) and "tuple" in kind_:
            fields = [f for f in kind_["tuple"] if f is not None]
        for f in fields:
            visit(f, module, owner)
        for i in inner.get("impls", []):
            visit(i, module, owner)
    elif k == "enum":
        for v in inner["variants"]:
            visit(v, module, owner)
        for i in inner.get("impls", []):
            visit(i, module, owner)
    elif k == "variant":
        vk = inner["kind"]
        if isinstance(vk, dict) and "struct" in vk:
            for f in vk["struct"]["fields"]:
                visit(f, module, owner)


visit(root, None)
total = sum(v for k, v in count.items() if k != "module")
print(f"{total} reachable public items:", dict(sorted(count.items())))
if "--types" in sys.argv:
    for t, n in by_type.most_common(200):
        print(f"{n:5} {t}")
if "--modules" in sys.argv:
    for m, n in by_module.most_common():
        print(f"{n:5} {m}")
