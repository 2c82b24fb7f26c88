#!/usr/bin/env python3
"""A SPIR-V disassembly (spirv-dis --raw-id) in a form independent of the order of its
declarations: every global id (type, constant, variable) is named by what defines it (its opcode
and operands, named the same way, and for variables and structs their decorations), the
declarations are listed sorted, and the functions' ids are numbered in the order they appear.
Two modules with the same form run the same instructions on the same types, constants and
variables; they may differ only in the order in which they declare them.

Usage: spirv_canonical.py FILE  (prints the form)
       spirv_canonical.py A B   (exit 0 if A and B have the same form, 1 if not)
"""
import re
import sys

ID = re.compile(r"%[0-9A-Za-z_]+")


def parse(path):
    lines = []
    for raw in open(path, encoding="utf-8"):
        line = raw.split(";", 1)[0].strip()
        if not line:
            continue
        m = re.match(r"(%\S+)\s*=\s*(\S+)\s*(.*)$", line)
        if m:
            lines.append((m.group(1), m.group(2), m.group(3).split()))
        else:
            parts = line.split()
            lines.append((None, parts[0], parts[1:]))
    return lines


def canonical(path):
    lines = parse(path)
    first_function = next((k for k, (_, op, _) in enumerate(lines) if op == "OpFunction"), len(lines))
    head, body = lines[:first_function], lines[first_function:]
    defs = {res: (op, args) for res, op, args in head if res}
    decorations = {}
    for res, op, args in head:
        if op in ("OpDecorate", "OpMemberDecorate") and args:
            decorations.setdefault(args[0], []).append(" ".join([op] + args[1:]))
    names = {}

    def name(token, local):
        if not ID.fullmatch(token):
            return token
        if token in local:
            return local[token]
        if token in defs:
            if token not in names:
                names[token] = "<pending>"  # a forward pointer refers back to itself
                op, args = defs[token]
                inner = ",".join(name(a, {}) for a in args)
                decos = ";".join(sorted(decorations.get(token, [])))
                names[token] = f"{op}({inner})" + (f"[{decos}]" if decos else "")
            return names[token]
        local[token] = f"%L{len(local)}"
        return local[token]

    out = []
    for res, op, args in head:
        if op in ("OpDecorate", "OpMemberDecorate"):
            continue  # part of the names of what they decorate
        if res:
            out.append(("decl", name(res, {})))
        else:
            out.append(("head", " ".join([op] + [name(a, {}) for a in args])))
    local = {}
    code = []
    for res, op, args in body:
        text = " ".join([op] + [name(a, local) for a in args])
        code.append((name(res, local) + " = " + text) if res else text)
    heads = sorted(x for kind, x in out if kind == "head")
    decls = sorted(x for kind, x in out if kind == "decl")
    return heads + decls + code


def main(argv):
    if len(argv) == 2:
        print("\n".join(canonical(argv[1])))
        return 0
    if len(argv) == 3:
        return 0 if canonical(argv[1]) == canonical(argv[2]) else 1
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
