"""Checks real answers of the console against the schemas its OpenAPI document gives them
(tools/api-fuzz.sh runs it before fuzzing).

Fuzzing meets the stored runs only as an empty list, so this records one: a short
observation, stopped after a few seconds, leaves a run with summary metrics and an event
log. Then `GET /runs`, `GET /runs/{id}` and `GET /profile` are validated with the
`jsonschema` package (JSON Schema 2020-12, the dialect of OpenAPI 3.1) against the
document the binary serves, its `$ref`s resolved within it. Every problem is printed;
the exit status is the number of answers that failed.

    api_responses.py API_ROOT TOKEN
"""

import json
import sys
import time
import urllib.request

import jsonschema
from referencing import Registry, Resource
from referencing.jsonschema import DRAFT202012


def call(api, token, method, path, body=None):
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(api + path, data=data, method=method)
    request.add_header("Authorization", "Bearer " + token)
    if data is not None:
        request.add_header("Content-Type", "application/json")
    with urllib.request.urlopen(request, timeout=30) as r:
        text = r.read()
    return json.loads(text) if text else None


def response_schema(document, path, status="200"):
    """The JSON schema of `GET path`'s answer with `status`."""
    answer = document["paths"][path]["get"]["responses"][status]
    return answer["content"]["application/json"]["schema"]


def wait_for(what, predicate, timeout_s=60.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.2)
    raise SystemExit(f"api-responses: {what} did not happen within {timeout_s:.0f} s")


def main():
    api, token = sys.argv[1].rstrip("/"), sys.argv[2]
    document = call(api, token, "GET", "/openapi.json")
    resource = Resource.from_contents(document, default_specification=DRAFT202012)
    registry = Registry().with_resource("urn:feedtrack-api", resource)

    started = call(api, token, "POST", "/observations", {
        "declination_deg": 30.0,
        "hour_angle_start_deg": -8.0,
        "hour_angle_end_deg": -7.5,
        "label": "api-responses",
    })
    run_id = started["run_id"]
    wait_for("tracking", lambda: call(api, token, "GET", "/status")["mode"] == "tracking")
    time.sleep(3.0)
    call(api, token, "POST", "/observations/stop")
    run = wait_for(
        f"the end of run {run_id}",
        lambda: (r := call(api, token, "GET", f"/runs/{run_id}"))["outcome"] != "running" and r,
    )
    if not run["events"] or run["metrics"] is None or run["ticks"] <= 0:
        print(f"api-responses: run {run_id} ended without events, metrics or ticks: {run}")
        return 1

    failed = 0
    for path, filled, answer in [
        ("/runs", "/runs", call(api, token, "GET", "/runs")),
        ("/runs/{id}", f"/runs/{run_id}", run),
        ("/profile", "/profile", call(api, token, "GET", "/profile")),
    ]:
        schema = {"$ref": "urn:feedtrack-api#" + pointer_of(document, path)}
        validator = jsonschema.Draft202012Validator(schema, registry=registry)
        errors = sorted(validator.iter_errors(answer), key=lambda e: list(e.absolute_path))
        for e in errors:
            where = "/".join(str(p) for p in e.absolute_path) or "(the answer)"
            print(f"api-responses: GET {filled}: {where}: {e.message}")
        failed += bool(errors)
        print(f"api-responses: GET {filled}: {'FAILED' if errors else 'as documented'}")
    return failed


def pointer_of(document, path):
    """The JSON pointer of `GET path`'s 200 schema in the document (checked to exist)."""
    response_schema(document, path)
    escaped = path.replace("~", "~0").replace("/", "~1")
    return f"/paths/{escaped}/get/responses/200/content/application~1json/schema"


if __name__ == "__main__":
    sys.exit(main())
