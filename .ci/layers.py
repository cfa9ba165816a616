#!/usr/bin/env python3
"""Check the workspace's crate layering against the table in .ci/layers.toml.

The table says what each workspace crate may depend on; `cargo metadata` says what it
does depend on. Only normal and build dependencies count: dev-dependencies are exempt.

Table sections:

  [layers]          layer = [the other layers its crates may use]. A crate may always
                    use its own layer. Siblings (robot, sim) simply don't list each other.
  [crates.NAME]     layer; path (the crate's folder relative to the workspace root);
                    allowed (exactly the workspace crates it may depend on directly);
                    optional external (the only external crates it may depend on
                    directly; omitted = unchecked).
  [forbidden.RULE]  crates and/or layers whose transitive closure is checked; deps
                    (names or globs such as "re_*") and/or dep_layers that must not
                    appear anywhere in it.
  [only]            external crate (name or glob) = [the only workspace crates that may
                    depend on it directly].

The table itself must be consistent: `allowed` may name only declared crates of the
crate's own layer or of layers its layer may use.

Checks: every workspace member is declared and every declared crate is a member (at
its declared path); each crate's direct workspace dependencies are in its `allowed`
list and its direct externals in `external` (when given); no [forbidden] crate is
reachable (the shortest path is shown); [only] crates are direct dependencies only of
their owners.

Usage: python3 .ci/layers.py [--metadata FILE] [--table FILE]
Without --metadata it runs `cargo metadata --format-version 1` in the workspace root.
Exit status: 0 clean; 1 violations (one line each on stdout); 2 malformed table, or
metadata that cargo could not produce or that lacks the resolve graph.
"""

import argparse
import fnmatch
import json
import subprocess
import sys
import tomllib
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TABLE = ROOT / ".ci" / "layers.toml"
TABLE_NAME = ".ci/layers.toml"

TABLE_KEYS = {"layers", "crates", "forbidden", "only"}
CRATE_KEYS = {"layer", "path", "allowed", "external"}
RULE_KEYS = {"crates", "layers", "deps", "dep_layers"}


class TableError(Exception):
    """The layer table is malformed or inconsistent (exit status 2)."""


class MetadataError(Exception):
    """cargo metadata failed or lacks what the check needs (exit status 2)."""


# --- the table ----------------------------------------------------------------------


def table_of(value, where):
    if not isinstance(value, dict):
        raise TableError(f"{where}: missing, or not a table")
    return value


def strings(value, where):
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise TableError(f"{where}: missing, or not a list of strings")
    return value


def known(names, universe, what, where):
    for name in names:
        if name not in universe:
            raise TableError(f"{where}: unknown {what} {name!r}")
    return names


def no_extra_keys(entry, allowed, where):
    extra = sorted(set(entry) - allowed)
    if extra:
        raise TableError(f"{where}: unknown key(s) {', '.join(extra)}")


def validate_table(table):
    """Raise TableError unless the table is well formed and agrees with its [layers]."""
    no_extra_keys(table, TABLE_KEYS, "table")
    layers = table_of(table.get("layers"), "[layers]")
    for layer, uses in layers.items():
        if layer in known(strings(uses, f"[layers] {layer}"), layers, "layer", f"[layers] {layer}"):
            raise TableError(f"[layers] {layer}: lists itself")
    crates = table_of(table.get("crates"), "[crates]")
    for name, entry in crates.items():
        validate_crate_layer(name, entry, layers)
    for name in crates:
        validate_crate(name, table)
    for rule, entry in table_of(table.get("forbidden", {}), "[forbidden]").items():
        validate_rule(rule, table_of(entry, f"[forbidden.{rule}]"), table)
    for pattern, owners in table_of(table.get("only", {}), "[only]").items():
        known(strings(owners, f"[only] {pattern}"), crates, "crate", f"[only] {pattern}")
    return table


def validate_crate_layer(name, entry, layers):
    where = f"[crates.{name}]"
    no_extra_keys(table_of(entry, where), CRATE_KEYS, where)
    if entry.get("layer") not in layers:
        raise TableError(f"{where}: layer {entry.get('layer')!r} is not in [layers]")


def validate_crate(name, table):
    where = f"[crates.{name}]"
    crates, entry = table["crates"], table["crates"][name]
    if not isinstance(entry.get("path", ""), str):
        raise TableError(f"{where}: path is not a string")
    strings(entry.get("external", []), f"{where} external")
    layer = entry["layer"]
    usable = {layer, *table["layers"][layer]}
    for dep in known(strings(entry.get("allowed"), f"{where} allowed"), crates, "crate", where):
        if dep == name:
            raise TableError(f"{where}: allows itself")
        if crates[dep]["layer"] not in usable:
            raise TableError(
                f"{where}: allows {dep} ({crates[dep]['layer']}), "
                f"a layer that {layer} may not use")


def validate_rule(rule, entry, table):
    where = f"[forbidden.{rule}]"
    no_extra_keys(entry, RULE_KEYS, where)
    known(strings(entry.get("crates", []), f"{where} crates"), table["crates"], "crate", where)
    for key in ("layers", "dep_layers"):
        known(strings(entry.get(key, []), f"{where} {key}"), table["layers"], "layer", where)
    strings(entry.get("deps", []), f"{where} deps")
    if not (entry.get("crates") or entry.get("layers")):
        raise TableError(f"{where}: names no crates or layers to check")
    if not (entry.get("deps") or entry.get("dep_layers")):
        raise TableError(f"{where}: forbids nothing")


def read_table(path):
    try:
        with open(path, "rb") as f:
            return validate_table(tomllib.load(f))
    except OSError as e:
        raise TableError(f"cannot read: {e}") from e
    except tomllib.TOMLDecodeError as e:
        raise TableError(f"not TOML: {e}") from e


def matches(name, patterns):
    return any(fnmatch.fnmatchcase(name, p) for p in patterns)


def layer_of(table, name):
    return table["crates"].get(name, {}).get("layer", "undeclared")


# --- the metadata -------------------------------------------------------------------


@dataclass
class Graph:
    """The resolve graph, by package id, with names from `packages`."""

    names: dict = field(default_factory=dict)    # package id → package name
    members: dict = field(default_factory=dict)  # workspace crate name → package id
    paths: dict = field(default_factory=dict)    # workspace crate name → folder (relative)
    deps: dict = field(default_factory=dict)     # package id → ids of normal/build deps


def runtime_deps(node):
    """Ids of a resolve node's normal and build dependencies; dev-only ones dropped."""
    ids = []
    for dep in node.get("deps", []):
        kinds = dep.get("dep_kinds")
        if kinds is None:
            raise MetadataError("resolve deps lack dep_kinds (cargo older than 1.41?)")
        if any(k.get("kind") != "dev" for k in kinds):
            ids.append(dep["pkg"])
    return ids


def member_path(package, root):
    folder = Path(package["manifest_path"]).parent
    try:
        return folder.relative_to(root).as_posix()
    except ValueError:
        return folder.as_posix()


def load_graph(metadata):
    if not metadata.get("resolve"):
        raise MetadataError("metadata has no resolve graph (run without --no-deps)")
    try:
        packages = {p["id"]: p for p in metadata["packages"]}
        graph = Graph(names={i: p["name"] for i, p in packages.items()})
        root = metadata.get("workspace_root")
        for i in metadata["workspace_members"]:
            graph.members[packages[i]["name"]] = i
            if root:
                graph.paths[packages[i]["name"]] = member_path(packages[i], Path(root))
        graph.deps = {n["id"]: runtime_deps(n) for n in metadata["resolve"]["nodes"]}
    except (KeyError, TypeError) as e:
        raise MetadataError(f"unexpected metadata shape: missing {e}") from e
    return graph


def read_metadata(path):
    if path is None:
        return run_cargo_metadata()
    try:
        with (sys.stdin if path == "-" else open(path, encoding="utf-8")) as f:
            return json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        raise MetadataError(f"cannot read {path}: {e}") from e


def run_cargo_metadata():
    cmd = ["cargo", "metadata", "--format-version", "1"]
    try:
        done = subprocess.run(cmd, cwd=ROOT, stdout=subprocess.PIPE, text=True)
    except OSError as e:
        raise MetadataError(f"cannot run cargo: {e}") from e
    if done.returncode != 0:
        raise MetadataError(f"`{' '.join(cmd)}` failed with status {done.returncode}")
    try:
        return json.loads(done.stdout)
    except json.JSONDecodeError as e:
        raise MetadataError(f"cargo metadata printed no JSON: {e}") from e


# --- the checks ---------------------------------------------------------------------


def check(table, metadata):
    """Violations of a validated table by the metadata, with crate and edge counts."""
    graph = load_graph(metadata)
    violations = check_coverage(table, graph)
    edges = 0
    for name in sorted(set(table["crates"]) & set(graph.members)):
        direct = graph.deps.get(graph.members[name], [])
        edges += len(direct)
        violations += check_direct(name, sorted({graph.names[d] for d in direct}), table, graph)
    violations += check_forbidden(table, graph)
    return violations, len(graph.members), edges


def check_coverage(table, graph):
    """Undeclared members, stale entries, and crates that moved."""
    declared, found = set(table["crates"]), set(graph.members)
    out = [f"{n}: workspace member not declared in {TABLE_NAME}" for n in sorted(found - declared)]
    out += [f"{n}: declared in {TABLE_NAME} but not a workspace member (stale entry)"
            for n in sorted(declared - found)]
    for name in sorted(declared & found):
        want, got = table["crates"][name].get("path"), graph.paths.get(name)
        if want is not None and got is not None and Path(want).as_posix() != got:
            out.append(f"{name}: declared at {want} in {TABLE_NAME}, but is at {got}")
    return out


def check_direct(name, deps, table, graph):
    """A crate's direct dependencies against its allowed/external lists and [only]."""
    entry, out = table["crates"][name], []
    for dep in deps:
        if dep in graph.members and dep not in entry["allowed"]:
            out.append(f"{name} ({entry['layer']}) → {dep} ({layer_of(table, dep)}): "
                       f"not in {name}'s allowed list")
        if dep not in graph.members and "external" in entry and not matches(dep, entry["external"]):
            out.append(f"{name} → {dep}: external crate not in {name}'s external list")
        for pattern, owners in table.get("only", {}).items():
            if fnmatch.fnmatchcase(dep, pattern) and name not in owners:
                out.append(f"{name} → {dep}: direct dependency allowed only in "
                           f"{', '.join(owners) or 'no crate'} ([only] {pattern})")
    return out


def check_forbidden(table, graph):
    """Forbidden crates reachable from the crates each [forbidden] rule covers."""
    out = []
    for rule, entry in table.get("forbidden", {}).items():
        def banned(dep, entry=entry):
            return matches(dep, entry.get("deps", [])) or \
                layer_of(table, dep) in entry.get("dep_layers", [])
        for name in rule_subjects(table, entry):
            if name in graph.members:
                why = f"forbidden in the {layer_of(table, name)} layer ([forbidden.{rule}])"
                out += [describe(path, why) for path in banned_paths(graph, graph.members[name], banned)]
    return out


def rule_subjects(table, entry):
    layers = set(entry.get("layers", []))
    by_layer = [n for n, c in table["crates"].items() if c["layer"] in layers]
    return sorted(set(entry.get("crates", [])) | set(by_layer))


def banned_paths(graph, start, banned):
    """The shortest path (names) to each banned crate reachable from start.

    The search does not look past a banned crate: its own dependencies would only
    repeat the same violation.
    """
    parent, queue, paths = {start: None}, deque([start]), []
    while queue:
        node = queue.popleft()
        for dep in graph.deps.get(node, []):
            if dep in parent:
                continue
            parent[dep] = node
            if banned(graph.names[dep]):
                paths.append(trace(graph, parent, dep))
            else:
                queue.append(dep)
    return sorted(paths, key=lambda p: (p[-1], len(p)))


def trace(graph, parent, node):
    path = []
    while node is not None:
        path.append(graph.names[node])
        node = parent[node]
    return path[::-1]


def describe(path, why):
    via = f" (via {' → '.join(path[1:-1])})" if len(path) > 2 else ""
    return f"{path[0]} → {path[-1]}{via}: {why}"


# --- the command --------------------------------------------------------------------


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--metadata", metavar="FILE",
                        help="cargo metadata JSON ('-' for stdin); default: run cargo metadata")
    parser.add_argument("--table", metavar="FILE", default=TABLE, help=f"default: {TABLE_NAME}")
    args = parser.parse_args(argv)
    try:
        table = read_table(args.table)
    except TableError as e:
        print(f"layers: malformed table {args.table}: {e}", file=sys.stderr)
        return 2
    try:
        violations, crates, edges = check(table, read_metadata(args.metadata))
    except MetadataError as e:
        print(f"layers: {e}", file=sys.stderr)
        return 2
    for line in violations:
        print(line)
    if violations:
        print(f"layers: {len(violations)} violation(s) of {TABLE_NAME}", file=sys.stderr)
        return 1
    print(f"layers ok: {crates} crates, {edges} edges checked")
    return 0


if __name__ == "__main__":
    sys.exit(main())
