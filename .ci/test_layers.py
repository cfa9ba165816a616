#!/usr/bin/env python3
"""Tests of .ci/layers.py on small fake `cargo metadata` graphs and the real table.

Run: python3 .ci/test_layers.py   (or python3 -m unittest discover -s .ci)
"""

import contextlib
import copy
import io
import json
import sys
import tempfile
import unittest
from pathlib import Path

sys.dont_write_bytecode = True  # no .ci/__pycache__ in the clone
sys.path.insert(0, str(Path(__file__).resolve().parent))
import layers  # noqa: E402

ROOT = "/work/main"
TABLE = layers.read_table(layers.TABLE)

# Workspace crate → path, as declared.
PATHS = {name: entry["path"] for name, entry in TABLE["crates"].items()}

# External dependencies of a clean graph; the workspace edges come from `allowed`.
EXTERNAL = {
    "doorsim-msgs": ["serde", "thiserror"],
    "doorsim-perception": ["rand", "serde", ("rand_chacha", "dev")],
    "doorsim-control": ["serde", ("cc", "build")],
    "doorsim-sim": ["rapier2d", "rand"],
    "doorsim-render": ["wgpu", "glam"],
    "doorsim-record": ["rerun"],
    "doorsim-cli": ["clap", ("tempfile", "dev")],
    "serde": ["serde_derive"],
    "rapier2d": ["parry2d", "glam"],
    "rerun": ["re_sdk"],
    "re_sdk": ["wgpu"],
}


def pkg_id(name, paths):
    if name in paths:
        return f"path+file://{ROOT}/{paths[name]}#{name}@0.1.0"
    return f"registry+https://github.com/rust-lang/crates.io-index#{name}@1.0.0"


def dep_entry(spec, paths):
    """A resolve dep from "name" (normal) or ("name", kind); kinds may be a list."""
    name, kinds = (spec, [None]) if isinstance(spec, str) else spec
    kinds = kinds if isinstance(kinds, list) else [kinds]
    return {
        "name": name.replace("-", "_"),
        "pkg": pkg_id(name, paths),
        "dep_kinds": [{"kind": k, "target": None} for k in kinds],
    }


def fake_metadata(edges, paths=PATHS):
    """cargo metadata for workspace `paths` and `edges` {crate: [dep specs]}."""
    names = set(paths) | set(edges)
    names |= {s if isinstance(s, str) else s[0] for deps in edges.values() for s in deps}

    def package(name):
        manifest = f"{ROOT}/{paths[name]}/Cargo.toml" if name in paths else \
            f"/root/.cargo/registry/src/index.crates.io-0/{name}-1.0.0/Cargo.toml"
        return {"id": pkg_id(name, paths), "name": name, "version": "1.0.0",
                "source": None if name in paths else
                "registry+https://github.com/rust-lang/crates.io-index",
                "manifest_path": manifest}

    nodes = [{"id": pkg_id(n, paths), "deps": [dep_entry(s, paths) for s in edges.get(n, [])]}
             for n in sorted(names)]
    return {
        "packages": [package(n) for n in sorted(names)],
        "workspace_members": [pkg_id(n, paths) for n in sorted(paths)],
        "workspace_root": ROOT,
        "resolve": {"nodes": nodes, "root": None},
        "version": 1,
    }


def clean_edges():
    edges = {n: list(e["allowed"]) for n, e in TABLE["crates"].items()}
    for name, deps in EXTERNAL.items():
        edges.setdefault(name, []).extend(deps)
    return edges


def violations(edges, paths=PATHS, table=TABLE):
    return layers.check(table, fake_metadata(edges, paths))[0]


class CleanGraph(unittest.TestCase):
    def test_clean_graph_passes(self):
        found, crates, edges = layers.check(TABLE, fake_metadata(clean_edges()))
        self.assertEqual(found, [])
        self.assertEqual(crates, 16)
        self.assertGreater(edges, 50)

    def test_dev_dependency_on_sim_from_perception_is_allowed(self):
        edges = clean_edges()
        edges["doorsim-perception"].append(("doorsim-sim", "dev"))
        self.assertEqual(violations(edges), [])

    def test_dependency_both_dev_and_normal_counts(self):
        edges = clean_edges()
        edges["doorsim-perception"].append(("doorsim-sim", ["dev", None]))
        self.assertIn("doorsim-perception (robot) → doorsim-sim (sim): "
                      "not in doorsim-perception's allowed list", violations(edges))


class Forbidden(unittest.TestCase):
    def test_robot_crate_reaching_sim_transitively_fails_with_path(self):
        edges = clean_edges()
        edges["doorsim-control"].append("doorsim-sim")
        found = violations(edges)
        self.assertIn("doorsim-stack → doorsim-sim (via doorsim-control): "
                      "forbidden in the robot layer ([forbidden.robot-side])", found)
        self.assertIn("doorsim-control (robot) → doorsim-sim (sim): "
                      "not in doorsim-control's allowed list", found)
        # Not looked past doorsim-sim: its rapier2d is the same violation.
        self.assertFalse([v for v in found if "rapier2d" in v], found)

    def test_forbidden_external_through_an_external(self):
        edges = clean_edges()
        edges["doorsim-perception"].append("geo-utils")
        edges["geo-utils"] = ["parry2d"]
        found = violations(edges)
        self.assertIn("doorsim-perception → parry2d (via geo-utils): "
                      "forbidden in the robot layer ([forbidden.robot-side])", found)
        self.assertIn("doorsim-stack → parry2d (via doorsim-perception → geo-utils): "
                      "forbidden in the robot layer ([forbidden.robot-side])", found)

    def test_glob_catches_re_crates(self):
        edges = clean_edges()
        edges["doorsim-msgs"] = ["serde", "re_types"]
        found = violations(edges)
        self.assertIn("doorsim-msgs → re_types: forbidden in the vocabulary layer "
                      "([forbidden.robot-side])", found)
        self.assertIn("doorsim-msgs → re_types: external crate not in doorsim-msgs's "
                      "external list", found)

    def test_build_dependency_counts(self):
        edges = clean_edges()
        edges["doorsim-control"].append(("wgpu", "build"))
        found = violations(edges)
        self.assertIn("doorsim-control → wgpu: forbidden in the robot layer "
                      "([forbidden.robot-side])", found)
        self.assertIn("doorsim-control → wgpu: direct dependency allowed only in "
                      "doorsim-render ([only] wgpu)", found)


class Only(unittest.TestCase):
    def test_rerun_directly_in_batch_fails(self):
        edges = clean_edges()
        edges["doorsim-batch"].append("rerun")
        self.assertEqual(violations(edges), [
            "doorsim-batch → rerun: direct dependency allowed only in doorsim-record "
            "([only] rerun)"])

    def test_rerun_through_record_is_fine_for_batch(self):
        # batch → record → rerun is transitive, and [only] is about direct deps.
        self.assertEqual(violations(clean_edges()), [])


class Coverage(unittest.TestCase):
    def test_undeclared_workspace_crate_fails(self):
        paths = dict(PATHS, **{"doorsim-extra": "extra"})
        self.assertEqual(violations(clean_edges(), paths),
                         ["doorsim-extra: workspace member not declared in .ci/layers.toml"])

    def test_stale_declared_crate_fails(self):
        paths = {n: p for n, p in PATHS.items() if n != "doorsim-eval"}
        edges = clean_edges()
        del edges["doorsim-eval"]
        edges["doorsim-cli"].remove("doorsim-eval")
        self.assertEqual(violations(edges, paths), [
            "doorsim-eval: declared in .ci/layers.toml but not a workspace member (stale entry)"])

    def test_moved_crate_fails(self):
        paths = dict(PATHS, **{"doorsim-camera": "camera"})
        self.assertEqual(violations(clean_edges(), paths), [
            "doorsim-camera: declared at sim/camera in .ci/layers.toml, but is at camera"])

    def test_undeclared_crate_as_a_dependency(self):
        paths = dict(PATHS, **{"doorsim-extra": "extra"})
        edges = clean_edges()
        edges["doorsim-sim"].append("doorsim-extra")
        self.assertIn("doorsim-sim (sim) → doorsim-extra (undeclared): "
                      "not in doorsim-sim's allowed list", violations(edges, paths))


class Table(unittest.TestCase):
    def broken(self, edit):
        table = copy.deepcopy(TABLE)
        edit(table)
        with self.assertRaises(layers.TableError) as caught:
            layers.validate_table(table)
        return str(caught.exception)

    def test_real_table_is_valid(self):
        self.assertEqual(len(TABLE["crates"]), 16)

    def test_robot_crate_may_not_allow_a_sim_crate(self):
        message = self.broken(lambda t: t["crates"]["doorsim-stack"]["allowed"].append("doorsim-sim"))
        self.assertIn("allows doorsim-sim (sim), a layer that robot may not use", message)

    def test_unknown_allowed_crate(self):
        message = self.broken(lambda t: t["crates"]["doorsim-cli"]["allowed"].append("doorsim-nope"))
        self.assertIn("unknown crate 'doorsim-nope'", message)

    def test_missing_layer_and_unknown_key(self):
        self.assertIn("layer 'robots' is not in [layers]",
                      self.broken(lambda t: t["crates"]["doorsim-control"].update(layer="robots")))
        self.assertIn("unknown key(s) alowed",
                      self.broken(lambda t: t["crates"]["doorsim-control"].update(alowed=[])))

    def test_allowed_is_required(self):
        self.assertIn("allowed: missing",
                      self.broken(lambda t: t["crates"]["doorsim-sim"].pop("allowed")))


class Command(unittest.TestCase):
    def run_main(self, metadata, table_text=None):
        with tempfile.TemporaryDirectory() as tmp:
            meta = Path(tmp, "metadata.json")
            meta.write_text(json.dumps(metadata))
            argv = ["--metadata", str(meta)]
            if table_text is not None:
                Path(tmp, "layers.toml").write_text(table_text)
                argv += ["--table", str(Path(tmp, "layers.toml"))]
            out, err = io.StringIO(), io.StringIO()
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                status = layers.main(argv)
        return status, out.getvalue(), err.getvalue()

    def test_ok(self):
        status, out, _ = self.run_main(fake_metadata(clean_edges()))
        self.assertEqual(status, 0)
        self.assertRegex(out, r"^layers ok: 16 crates, \d+ edges checked\n$")

    def test_violation_exits_1(self):
        edges = clean_edges()
        edges["doorsim-batch"].append("rerun")
        status, out, err = self.run_main(fake_metadata(edges))
        self.assertEqual(status, 1)
        self.assertIn("doorsim-batch → rerun", out)
        self.assertIn("1 violation(s)", err)

    def test_malformed_table_exits_2(self):
        status, _, err = self.run_main(fake_metadata(clean_edges()), "[layers]\nrobot = [\n")
        self.assertEqual(status, 2)
        self.assertIn("malformed table", err)

    def test_metadata_without_resolve_exits_2(self):
        metadata = dict(fake_metadata(clean_edges()), resolve=None)
        status, _, err = self.run_main(metadata)
        self.assertEqual(status, 2)
        self.assertIn("no resolve graph", err)


if __name__ == "__main__":
    unittest.main()
