"""Schemathesis hooks for feedtrack's API fuzzing (tools/api-fuzz.sh).

One extra check beyond schemathesis' own: a request the service refuses (4xx) changes
nothing. Before every mutating call the hook reads the state a request could change,
and after a refusal the check reads it again and compares.
"""

import json
import os
import urllib.request

import schemathesis

BASE = os.environ["FEEDTRACK_API"].rstrip("/")
TOKEN = os.environ.get("FEEDTRACK_TOKEN")
# Modes only a command leaves: a refused request must not move the machine out of them.
RESTING = {"idle", "fault", "estopped"}
_before = {}


def _get(path, method="GET"):
    request = urllib.request.Request(BASE + path, method=method)
    if TOKEN:
        request.add_header("Authorization", "Bearer " + TOKEN)
    with urllib.request.urlopen(request, timeout=10) as r:
        return json.load(r)


_own = []


def _own_name():
    """The name of the token the fuzzing runs with."""
    if not _own:
        _own.append(_get("/session")["name"])
    return _own[0]


def _state():
    gains = _get("/gains")
    gains.pop("current", None)
    runs = _get("/runs?limit=500")
    status = _get("/status")
    return {
        "mode": status["mode"],
        "gains": gains,
        "runs": sorted(r["id"] for r in runs["runs"]),
    }


@schemathesis.hook
def before_call(context, case, kwargs):
    # The stateful phase follows GET /session's `name` into DELETE /tokens/{name}: the
    # fuzzer's own token would be revoked and every later call refused. Another name is
    # revoked in its place (404); revoking is tested in cli::revoke.
    if case.method.upper() == "DELETE" and case.path == "/tokens/{name}" \
            and (case.path_parameters or {}).get("name") == _own_name():
        case.path_parameters["name"] = "not-the-fuzzers-own-token"
    # The command lease is taken again before every call (a fuzzed DELETE /lease gives
    # it up), so requests reach the handlers; the lease itself is tested in serve_auth.
    _get("/lease", method="POST")
    if case.method.upper() != "GET":
        _before[case.id] = _state()


@schemathesis.hook
def after_call(context, case, response):
    # An injected fault that took hold would go on acting on the machine while later cases
    # run, moving its mode between their before and after; it is cleared at once.
    if case.path == "/faults" and case.method.upper() == "POST" and response.status_code < 300:
        _get("/faults", method="DELETE")


@schemathesis.check
def rejected_request_changes_nothing(ctx, response, case):
    """A refused request leaves the gains, the stored runs and a resting mode as they were."""
    before = _before.pop(case.id, None)
    if before is None or not 400 <= response.status_code < 500:
        return None
    after = _state()
    changed = [k for k in ("gains", "runs") if before[k] != after[k]]
    if before["mode"] in RESTING and before["mode"] != after["mode"]:
        changed.append("mode")
    if changed:
        detail = "; ".join(f"{k}: {before[k]!r} -> {after[k]!r}" for k in changed)
        raise AssertionError(f"refused with {response.status_code}, yet changed {detail}")
    return None
