"""The demo's report.json against its schema, the tables of docs/demo-report.md: every key the
report has is documented there, every documented key that is required is present, and every value
has the documented type. Plain Python, no schema library.

    python3 tests/docs/check_report_schema.py [--schema docs/demo-report.md] [--self-test] REPORT.json...

--self-test also checks the checker: for each report, copies with a required key removed, an
undocumented key added and a value of the wrong type must each fail, naming the key.

The tables (see the page for how to read them): under a heading whose first code span names a
record, rows `| key | type | when | meaning |`; a row `*the keys of `R`*` takes record R's rows;
a table `| placeholder | keys |` defines the `<name>` placeholders. The root record is
`report.json`.
"""
import argparse
import copy
import itertools
import json
import pathlib
import re
import sys

ROOT = "report.json"
SCALARS = ("integer", "number", "string", "boolean")
WHENS = ("always", "full", "optional")
CODE = re.compile(r"`([^`]+)`")
PLACEHOLDER = re.compile(r"<([A-Za-z_]+)>")


class Row:
    def __init__(self, path, type_, when, where):
        self.path = tuple(path)  # pattern segments, relative to the record
        self.type = type_        # ("scalar", name) | ("object",) | ("record", name) | ("array", item)
        self.when = when
        self.where = where       # "docs/demo-report.md:LINE", for messages about the schema


def cells(line):
    # A Markdown table row's cells; "\|" is a pipe inside a cell.
    parts = re.split(r"(?<!\\)\|", line.strip())
    return [p.strip().replace("\\|", "|") for p in parts[1:-1]]


def parse_type(text):
    text = text.replace("`", "").strip()
    if text.startswith("array of "):
        return ("array", parse_type(text[len("array of "):]))
    if text in SCALARS:
        return ("scalar", text)
    if text == "object":
        return ("object",)
    return ("record", text)


class Schema:
    def __init__(self, path):
        self.file = pathlib.Path(path)
        self.records, self.includes, self.placeholders, self.errors = {}, {}, {}, []
        self._parse()
        self._resolve()
        self._validate()

    def _parse(self):
        record, table, name = None, None, self.file.name
        for number, line in enumerate(self.file.read_text(encoding="utf-8").splitlines(), 1):
            where = f"{name}:{number}"
            if line.startswith("#"):
                spans = CODE.findall(line)
                record, table = (spans[0] if spans else None), None
                continue
            if not line.startswith("|"):
                table = None
                continue
            row = cells(line)
            if table is None:
                header = [c.lower() for c in row]
                if header == ["key", "type", "when", "meaning"]:
                    if record is None:
                        self.errors.append(f"{where}: a key table under a heading that names no record")
                    table = "keys"
                    self.records.setdefault(record, [])
                    self.includes.setdefault(record, [])
                elif header == ["placeholder", "keys"]:
                    table = "placeholders"
                else:
                    table = "other"
                continue
            if set("".join(row)) <= set("-: "):
                continue  # the separator line
            if table == "placeholders":
                key = CODE.findall(row[0])
                m = PLACEHOLDER.fullmatch(key[0]) if key else None
                if not m:
                    self.errors.append(f"{where}: a placeholder is written `<name>`")
                    continue
                self.placeholders[m.group(1)] = CODE.findall(row[1])
            elif table == "keys":
                if len(row) != 4:
                    self.errors.append(f"{where}: a key row has 4 cells, not {len(row)}")
                    continue
                include = re.search(r"the keys of `([^`]+)`", row[0])
                if include:
                    self.includes[record].append((include.group(1), where))
                    continue
                key = CODE.findall(row[0])
                if len(key) != 1:
                    self.errors.append(f"{where}: the key cell holds one `path`")
                    continue
                if row[2] not in WHENS:
                    self.errors.append(f"{where}: when is one of {', '.join(WHENS)}, not '{row[2]}'")
                    continue
                self.records[record].append(Row(key[0].split("."), parse_type(row[1]), row[2], where))

    def _resolve(self):
        for record in self.records:
            seen = set()
            stack = list(self.includes[record])
            while stack:
                other, where = stack.pop()
                if other in seen:
                    continue
                seen.add(other)
                if other not in self.records:
                    self.errors.append(f"{where}: record `{other}` is not defined")
                    continue
                self.records[record] = self.records[record] + self.records[other]
                stack.extend(self.includes[other])

    def _validate(self):
        if ROOT not in self.records:
            self.errors.append(f"{self.file.name}: no table for the record `{ROOT}`")
        for name, values in self.placeholders.items():
            try:
                self.values(name)
            except (KeyError, RecursionError):
                self.errors.append(f"{self.file.name}: placeholder <{name}> names an undefined or circular placeholder")
        for record, rows in self.records.items():
            paths = {}
            for r in rows:
                if r.path in paths:
                    self.errors.append(f"{r.where}: `{'.'.join(r.path)}` is also at {paths[r.path].where}")
                paths[r.path] = r
                t = r.type
                while t[0] == "array":
                    t = t[1]
                if t[0] == "record" and t[1] not in self.records:
                    self.errors.append(f"{r.where}: type `{t[1]}` is neither {', '.join(SCALARS)}, object nor a record")
                for seg in r.path:
                    for p in PLACEHOLDER.findall(seg):
                        if p not in self.placeholders:
                            self.errors.append(f"{r.where}: placeholder <{p}> is not defined")
            for r in rows:
                parent = paths.get(r.path[:-1])
                if len(r.path) > 1 and (parent is None or parent.type != ("object",)):
                    self.errors.append(f"{r.where}: `{'.'.join(r.path[:-1])}` is not an object row of `{record}`")

    def values(self, name, depth=0):
        out = []
        for v in self.placeholders[name]:
            m = PLACEHOLDER.fullmatch(v)
            if depth > 8:
                raise RecursionError(name)
            out.extend(self.values(m.group(1), depth + 1) if m else [v])
        return out

    def segment_regex(self, seg):
        parts, last = [], 0
        for m in PLACEHOLDER.finditer(seg):
            parts.append(re.escape(seg[last:m.start()]))
            parts.append("(?:" + "|".join(re.escape(v) for v in self.values(m.group(1))) + ")")
            last = m.end()
        parts.append(re.escape(seg[last:]))
        return re.compile("".join(parts))

    def expand(self, seg):
        # Every concrete key a pattern segment stands for.
        pieces = re.split(r"(<[A-Za-z_]+>)", seg)
        choices = [self.values(p[1:-1]) if PLACEHOLDER.fullmatch(p) else [p] for p in pieces]
        return ["".join(c) for c in itertools.product(*choices)]


class Checker:
    def __init__(self, schema, report):
        self.schema, self.report, self.errors, self.required = schema, report, [], []
        self.full = report.get("full") is True if isinstance(report, dict) else False

    def run(self):
        self.value(self.report, ("record", ROOT), ROOT, (), ())
        return self.errors

    def children(self, record, prefix):
        return [r for r in self.schema.records[record] if len(r.path) == len(prefix) + 1 and r.path[:-1] == prefix]

    def value(self, v, t, record, prefix, where):
        name = ".".join(where) or "(the report)"
        if t[0] == "array":
            if not isinstance(v, list):
                self.errors.append(f"{name}: {kind(v)}, documented as an array")
                return
            for i, item in enumerate(v):
                self.value(item, t[1], record, prefix, where[:-1] + (f"{where[-1]}[{i}]",) if where else (f"[{i}]",))
        elif t[0] == "scalar":
            if not scalar_is(v, t[1]):
                self.errors.append(f"{name}: {kind(v)}, documented as {t[1]}")
        else:
            if not isinstance(v, dict):
                self.errors.append(f"{name}: {kind(v)}, documented as {'an object' if t[0] == 'object' else t[1]}")
                return
            if t[0] == "record":
                record, prefix = t[1], ()
            self.object(v, record, prefix, where)

    def object(self, obj, record, prefix, where):
        rows = self.children(record, prefix)
        for key, v in obj.items():
            row = next((r for r in rows if self.schema.segment_regex(r.path[-1]).fullmatch(key)), None)
            if row is None:
                self.errors.append(f"{'.'.join(where + (key,))}: not documented in {self.schema.file.name} "
                                   f"(record `{record}`{', under `' + '.'.join(prefix) + '`' if prefix else ''})")
                continue
            self.value(obj[key], row.type, record, row.path, where + (key,))
        for r in rows:
            if r.when == "optional" or (r.when == "full" and not self.full):
                continue
            for key in self.schema.expand(r.path[-1]):
                self.required.append(where + (key,))
                if key not in obj:
                    why = "" if r.when == "always" else " in a --full report"
                    self.errors.append(f"{'.'.join(where + (key,))}: missing; {r.where} requires it{why}")


def kind(v):
    return "null" if v is None else {bool: "boolean", int: "integer", float: "number", str: "string",
                                     list: "an array", dict: "an object"}.get(type(v), type(v).__name__)


def scalar_is(v, name):
    if name == "boolean":
        return isinstance(v, bool)
    if name == "string":
        return isinstance(v, str)
    if name == "integer":
        return isinstance(v, int) and not isinstance(v, bool)
    return isinstance(v, (int, float)) and not isinstance(v, bool)  # number


def lookup(obj, path):
    parent = None
    for key in path:
        parent, obj = obj, obj[key]
    return parent, obj


def self_test(schema, report, label):
    # Each mutation must make the checker fail, naming the key it touched.
    checker = Checker(schema, report)
    checker.run()
    required = [p for p in checker.required if all("[" not in k for k in p)]
    shallow = min((p for p in required if len(p) >= 2), key=len)
    deep = max(required, key=len)
    deepest_object = max((p for p in required if isinstance(lookup(report, p)[1], dict)), key=len)
    number = next(p for p in required if scalar_is(lookup(report, p)[1], "number"))
    mutations = []
    for path in (shallow, deep):
        m = copy.deepcopy(report)
        parent, _ = lookup(m, path)
        del parent[path[-1]]
        mutations.append((f"without {'.'.join(path)}", m, ".".join(path)))
    for path in ((), deepest_object):
        m = copy.deepcopy(report)
        target = lookup(m, path)[1] if path else m
        target["undocumented_key"] = 1
        mutations.append((f"with {'.'.join(path + ('undocumented_key',))} added", m, ".".join(path + ("undocumented_key",))))
    m = copy.deepcopy(report)
    parent, _ = lookup(m, number)
    parent[number[-1]] = "1"
    mutations.append((f"with {'.'.join(number)} a string", m, ".".join(number)))
    failures = 0
    for what, m, key in mutations:
        errors = Checker(schema, m).run()
        named = [e for e in errors if e.startswith(key + ":")]
        print(f"  self-test, {label} {what}: {'fails as it should: ' + named[0] if named else 'NOT CAUGHT'}")
        failures += not named
    return failures


def main():
    here = pathlib.Path(__file__).resolve().parent
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--schema", default=str(here.parent.parent / "docs" / "demo-report.md"))
    ap.add_argument("--self-test", action="store_true")
    ap.add_argument("reports", nargs="+")
    args = ap.parse_args()
    schema = Schema(args.schema)
    if schema.errors:
        for e in schema.errors:
            print(e)
        print(f"{args.schema}: {len(schema.errors)} errors in the schema itself")
        return 1
    failed = 0
    for path in args.reports:
        try:
            report = json.loads(pathlib.Path(path).read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            print(f"{path}: cannot be read as JSON: {e}")
            failed += 1
            continue
        checker = Checker(schema, report)
        errors = checker.run()
        for e in errors:
            print(f"{path}: {e}")
        print(f"{path}: {len(checker.required)} required keys, {len(errors)} errors against {schema.file.name}"
              f" ({'full' if checker.full else 'short'} report)")
        failed += bool(errors)
        if args.self_test and not errors:
            failed += self_test(schema, report, pathlib.Path(path).parent.name + "/" + pathlib.Path(path).name)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
