#!/usr/bin/env python3
"""The Kubernetes Jobs of docs/jobs.md (ci/jobs/indexed-job.yaml), checked without a cluster.

  k8s-check.py validate FILE...
      Each YAML document must be a batch/v1 Job that the Kubernetes API's own types accept:
      deserialized into kubernetes.client.V1Job by the client's ApiClient (which checks
      types and required fields), after a walk over the same types that refuses any field
      they do not have (the client's models drop unknown fields silently) and any value of
      another JSON type than the field's (older clients coerce "8" to 8). Exit 1 naming
      each bad field by its path.

  k8s-check.py run FILE --dir DIR [--env NAME=VALUE]...
      Runs each Job's container command as its pods would, in DIR (the container's
      workingDir, the shared volume): the Indexed Job once per index with
      JOB_COMPLETION_INDEX set, then the other Jobs in order. The container's env is
      applied, then --env (the backend on a machine without a GPU). Checks that pod I wrote
      exactly tiles I*K .. I*K+K-1 of N (K = N / completions), by their sidecars, and that
      the pods' tiles cover 0..N once.
"""

import argparse
import json
import os
import re
import subprocess
import sys

import yaml
from kubernetes import client


def walk(value, kind, path, errors):
    """Refuses fields `kind` does not have and values of another JSON type, under `path`."""
    m = re.match(r"Optional\[(.*)\]$", kind)
    if m:
        kind = m.group(1)
    m = re.match(r"(?:List\[|list\[)(.*)\]$", kind)
    if m:
        if not isinstance(value, list):
            errors.append(f"{path}: a list expected ({kind}), got {type(value).__name__}")
            return
        for i, item in enumerate(value):
            walk(item, m.group(1), f"{path}[{i}]", errors)
        return
    m = re.match(r"(?:Dict\[str, |dict\(str, )(.*)[\])]$", kind)
    if m:
        if not isinstance(value, dict):
            errors.append(f"{path}: a map expected ({kind}), got {type(value).__name__}")
            return
        for k, v in value.items():
            walk(v, m.group(1), f"{path}.{k}", errors)
        return
    primitive = {"str": str, "int": int, "float": (int, float), "bool": bool}
    if kind in primitive:
        bad = not isinstance(value, primitive[kind]) or (
            kind in ("int", "float") and isinstance(value, bool)
        )
        if bad:
            errors.append(f"{path}: {kind} expected, got {type(value).__name__} {value!r}")
        return
    if kind in ("object", "datetime", "date"):
        return
    model = getattr(client, kind, None) or getattr(client.models, kind)
    if not isinstance(value, dict):
        errors.append(f"{path}: an object ({kind}) expected, got {type(value).__name__}")
        return
    by_json = {j: p for p, j in model.attribute_map.items()}
    for key, item in value.items():
        if key not in by_json:
            errors.append(f"{path}.{key}: unknown field of {kind}")
            continue
        walk(item, model.openapi_types[by_json[key]], f"{path}.{key}", errors)


def jobs(path):
    with open(path) as f:
        return [d for d in yaml.safe_load_all(f) if d is not None]


def validate(paths):
    api = client.ApiClient()
    failed = False
    for path in paths:
        for n, doc in enumerate(jobs(path)):
            where = f"{path}: document {n}"
            errors = []
            if not isinstance(doc, dict):
                errors.append("not a mapping")
            elif (doc.get("apiVersion"), doc.get("kind")) != ("batch/v1", "Job"):
                errors.append(
                    f"apiVersion/kind {doc.get('apiVersion')}/{doc.get('kind')}, not batch/v1/Job"
                )
            else:
                walk(doc, "V1Job", "Job", errors)
                try:
                    api.deserialize(json.dumps(doc), "V1Job", None)
                except Exception as e:  # the client's own checks of types and required fields
                    errors.append(f"kubernetes.client.V1Job refuses it: {e}")
            if errors:
                failed = True
                for e in errors:
                    print(f"{where}: {e}", file=sys.stderr)
            else:
                print(f"{where}: Job {doc['metadata']['name']}: a valid V1Job")
    return 1 if failed else 0


def tiles_in(tiles_dir):
    """{tile index: tile count} of the sidecars in tiles_dir."""
    found = {}
    if os.path.isdir(tiles_dir):
        for name in os.listdir(tiles_dir):
            if name.endswith(".pfm.json"):
                with open(os.path.join(tiles_dir, name)) as f:
                    side = json.load(f)
                found[name] = (side["tile"], side["tiles"])
    return found


def run(path, workdir, overrides):
    def pod(container, index):
        env = dict(os.environ)
        for e in container.get("env", []):
            env[e["name"]] = e["value"]
        env.update(overrides)
        if index is not None:
            env["JOB_COMPLETION_INDEX"] = str(index)
        argv = container.get("command", []) + container.get("args", [])
        shown = "" if index is None else f" JOB_COMPLETION_INDEX={index}"
        print(f"pod{shown}: {' '.join(argv)}", flush=True)
        subprocess.run(argv, env=env, cwd=workdir, check=True)

    tiles_dir = os.path.join(workdir, "tiles")
    covered = []
    for doc in jobs(path):
        spec = doc["spec"]
        (container,) = spec["template"]["spec"]["containers"]
        if spec.get("completionMode") != "Indexed":
            pod(container, None)
            continue
        count = spec["completions"]
        for index in range(count):
            before = tiles_in(tiles_dir)
            pod(container, index)
            new = {k: v for k, v in tiles_in(tiles_dir).items() if k not in before}
            total = {n for _, n in new.values()}
            if len(total) != 1:
                sys.exit(f"index {index}: wrote tiles of {sorted(total)} tiles (one N expected)")
            (n,) = total
            per = n // count
            got = sorted(t for t, _ in new.values())
            want = list(range(index * per, (index + 1) * per))
            if n % count or got != want:
                sys.exit(f"index {index}: wrote tiles {got} of {n}, expected {want}")
            print(f"index {index}: tiles {got[0]}..{got[-1]} of {n}")
            covered += got
        if sorted(covered) != list(range(len(covered))):
            sys.exit(f"the pods' tiles {sorted(covered)} do not cover 0..N once")
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="what", required=True)
    v = sub.add_parser("validate")
    v.add_argument("files", nargs="+")
    r = sub.add_parser("run")
    r.add_argument("file")
    r.add_argument("--dir", required=True)
    r.add_argument("--env", action="append", default=[], metavar="NAME=VALUE")
    a = parser.parse_args()
    if a.what == "validate":
        return validate(a.files)
    overrides = dict(e.split("=", 1) for e in a.env)
    return run(a.file, a.dir, overrides)


if __name__ == "__main__":
    sys.exit(main())
