#!/usr/bin/env python3
"""Every package locked in web/package-lock.json must run on Debian 12's Node.js.

npm only warns about a package whose `engines.node` excludes the running Node.js, and the
UI then fails to build on a plain Debian 12 machine. This checks each locked package's range
against the Node.js that `deps.debian.txt` installs there.
"""
import json
import re
import sys
from pathlib import Path

DEBIAN_12_NODE = (18, 20, 4)


def parse_version(text):
    """'18', '18.2', '18.2.1' or 'x'-wildcards -> (parts, number of given parts)."""
    parts = [p for p in text.split(".") if p not in ("x", "X", "*")]
    numbers = [int(p) for p in parts]
    return tuple(numbers + [0] * (3 - len(numbers))), len(numbers)


def satisfies_comparator(version, comparator):
    match = re.fullmatch(r"(>=|<=|>|<|=|\^|~)?\s*v?([0-9xX*.]+)", comparator)
    if not match:
        raise ValueError(f"unsupported range term {comparator!r}")
    operator, (bound, given) = match.group(1) or "=", parse_version(match.group(2))
    if operator == ">=":
        return version >= bound
    if operator == ">":
        return version > bound
    if operator == "<=":
        return version <= bound
    if operator == "<":
        return version < bound
    if operator == "^":
        first_nonzero = next((i for i, n in enumerate(bound) if n != 0), given - 1)
        keep = max(min(first_nonzero, given - 1), 0) + 1
        return version >= bound and version[:keep] == bound[:keep]
    if operator == "~":
        keep = 2 if given >= 2 else 1
        return version >= bound and version[:keep] == bound[:keep]
    return version[:given] == bound[:given]


def satisfies(version, node_range):
    """An npm semver range: alternatives joined by '||', each a space-separated conjunction."""
    for alternative in node_range.split("||"):
        terms = re.findall(r"(?:>=|<=|>|<|=|\^|~)?\s*v?[0-9xX*.]+", alternative)
        if terms and all(satisfies_comparator(version, t.strip()) for t in terms):
            return True
    return False


def main():
    lock_path = Path(sys.argv[1] if len(sys.argv) > 1 else "web/package-lock.json")
    lock = json.loads(lock_path.read_text())
    node = ".".join(map(str, DEBIAN_12_NODE))
    refused = []
    for name, package in lock["packages"].items():
        node_range = (package.get("engines") or {}).get("node")
        if node_range and not satisfies(DEBIAN_12_NODE, node_range):
            refused.append(f"{name or 'web'} {package.get('version', '')} needs node {node_range}")
    for line in refused:
        print(f"{lock_path}: {line}, Debian 12 has {node}")
    if refused:
        return 1
    print(f"{lock_path}: {len(lock['packages'])} locked packages run on Node.js {node}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
