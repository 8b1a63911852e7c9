#!/usr/bin/env python3
"""The Parquet telemetry read back by pyarrow and compared with the CSV, value by value.

`make parquet-roundtrip` (part of `make test`) runs it with pyarrow from PyPI in a venv.
It runs the real binary twice:

1. `feedtrack simulate --format csv` and `--format parquet` on the same seed;
2. `feedtrack serve` on a fresh database, one observation of about 12 s, and the run's
   `telemetry.csv` and `telemetry.parquet` fetched over HTTP with a viewer's token.

For each pair: the same column names in the same order, every column DOUBLE but `utc`, a
timestamp (µs, UTC) equal to the instant of the CSV's ISO 8601 text as Python's
`datetime` reads it, the same
number of rows, row groups of ROW_GROUP_ROWS rows (the last one shorter), a unit for
every column in the key-value metadata `feedtrack.units`, and every value: an empty CSV
field is a null, any other field is parsed as a float and must equal the Parquet double
exactly (the CSV prints each double's shortest round-trip form, so parsing it gives
back the same double). Then the comparison itself is shown to fail on a copy of the
file with one row dropped, one value moved by one ulp, one value made null, and two
columns swapped.

    tools/parquet-roundtrip.py [--binary PATH]   (default: target/debug/feedtrack)
"""

import argparse
from array import array
import csv
import datetime
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

# `feedtrack_sim::parquet::ROW_GROUP_ROWS`.
ROW_GROUP_ROWS = 10_000
NAN = float("nan")
SHORT_TRACK = ["--hour-angle-start-deg", "-8", "--hour-angle-end-deg", "-7.8", "--settle-s", "2"]


class Mismatch(Exception):
    pass


_parsed = {}


def read_csv(path):
    """The header, the rows' fields, and each column's values as doubles (NaN where empty)."""
    if path not in _parsed:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
        header, rows = rows[0], rows[1:]
        columns = [utc_micros(fields) if name == "utc" else
                   array("d", [NAN if f == "" else float(f) for f in fields])
                   for name, fields in zip(header, zip(*rows))] if rows else [array("d") for _ in header]
        _parsed[path] = header, rows, columns
    return _parsed[path]


def utc_micros(fields):
    """The `utc` column's ISO 8601 texts as microseconds since the Unix epoch, read by
    Python's own `datetime` (None where empty)."""
    epoch = datetime.datetime(1970, 1, 1, tzinfo=datetime.timezone.utc)
    out = []
    for f in fields:
        if f == "":
            out.append(None)
            continue
        if not f.endswith("Z"):
            raise Mismatch(f"utc {f!r} does not end in Z")
        t = datetime.datetime.fromisoformat(f[:-1] + "+00:00")
        out.append((t - epoch) // datetime.timedelta(microseconds=1))
    return out


def doubles(column):
    """A Parquet column's doubles as bytes, NaN where null."""
    values = pc.fill_null(column, NAN).combine_chunks()
    buffer = values.buffers()[1]
    return buffer.to_pybytes()[values.offset * 8:(values.offset + len(values)) * 8]


def compare(csv_path, parquet_path):
    """Raises Mismatch at the first difference; returns (rows, row groups)."""
    header, rows, csv_columns = read_csv(csv_path)
    f = pq.ParquetFile(parquet_path)
    schema = f.schema_arrow
    if schema.names != header:
        raise Mismatch(f"columns differ: {schema.names[:5]}… against the CSV's {header[:5]}…")
    for field in schema:
        want = pa.timestamp("us", tz="UTC") if field.name == "utc" else pa.float64()
        if field.type != want:
            raise Mismatch(f"{field.name} is {field.type}, not {want}")
    if f.metadata.num_rows != len(rows):
        raise Mismatch(f"{f.metadata.num_rows} rows in the Parquet file, {len(rows)} in the CSV")
    groups = [f.metadata.row_group(i).num_rows for i in range(f.metadata.num_row_groups)]
    want = [ROW_GROUP_ROWS] * (len(rows) // ROW_GROUP_ROWS)
    if len(rows) % ROW_GROUP_ROWS:
        want.append(len(rows) % ROW_GROUP_ROWS)
    if groups != want:
        raise Mismatch(f"row groups of {groups} rows, expected {want}")
    units = json.loads((f.metadata.metadata or {}).get(b"feedtrack.units", b"{}"))
    missing = [c for c in header if not units.get(c)]
    if missing:
        raise Mismatch(f"no unit for {missing[:5]}")
    table = f.read()
    # Bit for bit, column by column: the sign of a zero counts, and a null must stand
    # exactly where the CSV field is empty.
    for c, name in enumerate(header):
        column = table.column(c)
        want = csv_columns[c]
        if name == "utc":
            # The instant, to the microsecond, as the CSV's text says it.
            got = pc.cast(column, pa.int64()).to_pylist()
            if got != want:
                i = next(i for i, (a, b) in enumerate(zip(got, want)) if a != b)
                raise Mismatch(f"utc row {i}: CSV {rows[i][c]!r}, Parquet {column[i].as_py()!r}")
            continue
        empty = [v != v for v in want]
        nulls = pc.is_null(column).to_pylist()
        if nulls != empty:
            i = next(i for i, (a, b) in enumerate(zip(nulls, empty)) if a != b)
            raise Mismatch(f"{name} row {i}: CSV {rows[i][c]!r}, Parquet {column[i].as_py()!r}")
        got = array("d")
        got.frombytes(doubles(column))
        if want.tobytes() != got.tobytes():
            i = next(i for i in range(len(want)) if want[i:i + 1].tobytes() != got[i:i + 1].tobytes())
            raise Mismatch(f"{name} row {i}: CSV {rows[i][c]}, Parquet {got[i]!r}")
    return len(rows), len(groups)


def rewritten(parquet_path, change, what):
    """A copy of the file, its table passed through `change`, in row groups of the same size."""
    copy = parquet_path + f".{what.replace(' ', '-')}.parquet"
    pq.write_table(change(pq.read_table(parquet_path)), copy, row_group_size=ROW_GROUP_ROWS)
    return copy


def must_fail(csv_path, parquet_path, broken, what):
    """`broken(table) -> table` written as a copy must make `compare` fail."""
    copy = rewritten(parquet_path, broken, what)
    try:
        compare(csv_path, copy)
    except Mismatch:
        return
    finally:
        os.remove(copy)
    raise SystemExit(f"parquet-roundtrip: the comparison missed {what}")


def with_value(table, column, row, change):
    values = table.column(column).to_pylist()
    values[row] = change(values[row])
    return table.set_column(column, table.schema.field(column), pa.array(values, pa.float64()))


def self_test(csv_path, parquet_path):
    # The copy unchanged passes: each failure below is the change's, not the rewrite's.
    copy = rewritten(parquet_path, lambda t: t, "unchanged")
    try:
        compare(csv_path, copy)
    except Mismatch as e:
        raise SystemExit(f"parquet-roundtrip: an unchanged copy fails: {e}")
    finally:
        os.remove(copy)
    # A value in the second row group, and one the CSV always has.
    row = ROW_GROUP_ROWS + 3
    column = pq.read_schema(parquet_path).get_field_index("feed_meas_pos_err_mm")
    must_fail(csv_path, parquet_path, lambda t: t.slice(0, t.num_rows - 1), "a dropped row")
    must_fail(csv_path, parquet_path,
              lambda t: with_value(t, column, row, lambda v: math.nextafter(v, math.inf)),
              "a value one ulp off")
    must_fail(csv_path, parquet_path, lambda t: with_value(t, column, row, lambda v: None),
              "a value made null")
    must_fail(csv_path, parquet_path,
              lambda t: pa.table([t.column(i) for i in [1, 0] + list(range(2, t.num_columns))],
                                 names=t.column_names),
              "two columns swapped")


def run(cmd, **kw):
    out = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if out.returncode != 0:
        raise SystemExit(f"parquet-roundtrip: {' '.join(cmd)} failed:\n{out.stderr}")
    return out


def simulated(binary, work):
    paths = []
    for fmt in ("csv", "parquet"):
        out = os.path.join(work, f"sim-{fmt}")
        run([binary, "simulate", "--out", out, "--seed", "11", "--format", fmt] + SHORT_TRACK)
        paths.append(os.path.join(out, f"telemetry.{fmt}"))
    return paths


def request(url, token, method="GET", body=None):
    headers = {"Authorization": f"Bearer {token}"}
    if body is not None:
        headers["Content-Type"] = "application/json"
        body = json.dumps(body).encode()
    req = urllib.request.Request(url, data=body, method=method, headers=headers)
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def served(binary, work):
    log_path = os.path.join(work, "serve.log")
    with open(log_path, "w") as log:
        server = subprocess.Popen(
            [binary, "serve", "--listen", "127.0.0.1:0", "--db", os.path.join(work, "runs.db"),
             "--sim-park", "paper-start"],
            stdout=log, stderr=subprocess.DEVNULL)
    try:
        text = ""
        for _ in range(300):
            text = open(log_path).read()
            if "#sign-in=" in text:
                break
            if server.poll() is not None:
                raise SystemExit("parquet-roundtrip: the service did not start")
            time.sleep(0.1)
        root = re.search(r"serving (http://\S+)", text).group(1).rstrip("/")
        api = f"{root}/api/v1"
        # The first start's one-time code, traded for the admin token.
        code = re.search(r"#sign-in=([A-Za-z0-9_]+)", text).group(1)
        status, answer = request(f"{api}/session/first-admin", "", "POST", {"code": code})
        assert status == 201, f"sign-in: {status} {answer!r}"
        admin = json.loads(answer)["token"]
        status, _ = request(f"{api}/lease", admin, "POST")
        assert status == 200, f"lease: {status}"
        status, body = request(f"{api}/observations", admin, "POST", {
            "declination_deg": 30, "hour_angle_start_deg": -8, "hour_angle_end_deg": 8,
            "feed_speed_mm_s": 5, "label": "parquet-roundtrip"})
        assert status == 201, f"observation: {status} {body!r}"
        run_id = json.loads(body)["run_id"]
        # Past 10 000 ticks, so that the file has a full row group and a short one.
        time.sleep(12)
        status, _ = request(f"{api}/observations/stop", admin, "POST")
        assert status == 200, f"stop: {status}"
        for _ in range(300):
            status, body = request(f"{api}/runs/{run_id}", admin)
            if status == 200 and json.loads(body)["outcome"] != "running":
                break
            time.sleep(0.1)
        else:
            raise SystemExit("parquet-roundtrip: the run was not closed")
        viewer = run([binary, "token", "add", "--role", "viewer", "--name", "roundtrip",
                      "--db", os.path.join(work, "runs.db")]).stdout.strip()
        paths = []
        for fmt in ("csv", "parquet"):
            status, data = request(f"{api}/runs/{run_id}/telemetry.{fmt}", viewer)
            assert status == 200, f"telemetry.{fmt}: {status}"
            path = os.path.join(work, f"served.{fmt}")
            with open(path, "wb") as f:
                f.write(data)
            paths.append(path)
        status, _ = request(f"{api}/runs/{run_id + 1}/telemetry.parquet", viewer)
        assert status == 404, f"an unknown run's Parquet file: {status}"
        return paths
    finally:
        server.terminate()
        server.wait(timeout=30)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(root, "target"))
    parser.add_argument("--binary", default=os.path.join(target, "debug", "feedtrack"))
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as work:
        for what, (csv_path, parquet_path) in (("simulate", simulated(args.binary, work)),
                                               ("served run", served(args.binary, work))):
            try:
                rows, groups = compare(csv_path, parquet_path)
            except Mismatch as e:
                raise SystemExit(f"parquet-roundtrip: {what}: {e}")
            if groups < 2:
                raise SystemExit(f"parquet-roundtrip: {what}: {rows} rows, too few for two row groups")
            self_test(csv_path, parquet_path)
            csv_size, pq_size = os.path.getsize(csv_path), os.path.getsize(parquet_path)
            print(f"parquet-roundtrip: {what}: {rows} rows in {groups} row groups, every value "
                  f"equal; {csv_size / rows:.0f} B/tick CSV, {pq_size / rows:.0f} B/tick Parquet")
    print("parquet-roundtrip: passed; a dropped row, a value one ulp off, a null and swapped "
          "columns each fail the comparison")


if __name__ == "__main__":
    main()
