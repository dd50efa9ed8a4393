"""Property-based fuzzing of the OpenAPI schema: no input makes the API answer 5xx.

Schemathesis generates the requests from the app's own OpenAPI document, operation by
operation, valid (positive) and schema-violating (negative); Hypothesis drives and shrinks
them. JSON schemas cannot express NaN, infinities or lone surrogates, so a third test takes
schemathesis' bodies and puts such values, and other odd strings, into them as raw JSON.
"""

import json
import math
import tempfile

import pytest
import schemathesis
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given
from hypothesis import settings as hyp_settings
from hypothesis import strategies as st

from snoflo.service.api.main import create_app
from snoflo.service.settings import Settings

#: servers, browsers or fuzzing in processes of their own: the full suite's (pyproject.toml)
pytestmark = pytest.mark.slow

_DATA = tempfile.mkdtemp(prefix="snoflo-fuzz-")
# schemathesis calls the app as host "testserver"
APP = create_app(
    Settings(data_dir=_DATA, max_queued=100_000, allowed_hosts=["testserver", "localhost"])
)
SCHEMA = schemathesis.openapi.from_asgi("/openapi.json", APP)
OPERATIONS = {op.label: op for op in (r.ok() for r in SCHEMA.get_all_operations())}
JSON_BODIES = ("POST /runs", "POST /sweeps", "POST /runs/{run_id}/resume")
MODES = (schemathesis.GenerationMode.POSITIVE, schemathesis.GenerationMode.NEGATIVE)
FUZZ = hyp_settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)

#: a float that json.dumps writes as 1e+300 and the test rewrites to 1e309 (inf once parsed)
_OVERFLOW = 1e300
ODD = st.sampled_from(
    [
        math.nan,
        math.inf,
        -math.inf,
        _OVERFLOW,
        -_OVERFLOW,
        "\ud800",
        "\udfff",
        "\x00",
        "\u202e",
        "\ufeff",
        "𝔘𝔫𝔦𝔠𝔬𝔡𝔢",
        "../../etc/passwd",
        "%00",
        "A" * 5000,
        "",
        10**400,
        -(10**30),
        True,
        None,
        [],
        {},
    ]
)


def test_every_route_is_fuzzed():
    assert {
        "POST /runs",
        "GET /runs/{run_id}",
        "POST /sweeps",
        "GET /sweeps/{sweep_id}/table",
        "POST /runs/{run_id}/resume",
        "GET /health",
    } <= set(OPERATIONS)


def _with_inputs(op) -> bool:
    return any(len(getattr(op, part)) for part in ("path_parameters", "query", "body"))


#: negative cases need an input to break: GET /health has none
CASES = [
    (label, mode)
    for label in sorted(OPERATIONS)
    for mode in MODES
    if mode is MODES[0] or _with_inputs(OPERATIONS[label])
]


@pytest.mark.parametrize("label, mode", CASES, ids=[f"{lb}-{m.value}" for lb, m in CASES])
@FUZZ
@given(data=st.data())
def test_no_server_errors(label, mode, data):
    case = data.draw(OPERATIONS[label].as_strategy(generation_mode=mode))
    response = case.call()
    assert response.status_code < 500, (case.method, case.formatted_path, response.text[:500])


def _leaves(value, path=()):
    """Paths of every value inside a JSON document, the document itself included."""
    yield path
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(value, list):
        for k, v in enumerate(value):
            yield from _leaves(v, (*path, k))


def _replace(doc, path, new):
    if not path:
        return new
    head, rest = path[0], path[1:]
    copy = dict(doc) if isinstance(doc, dict) else list(doc)
    copy[head] = _replace(doc[head], rest, new)
    return copy


@pytest.mark.parametrize("label", JSON_BODIES)
@FUZZ
@given(data=st.data())
def test_non_finite_numbers_and_odd_strings_never_give_5xx(label, data):
    case = data.draw(OPERATIONS[label].as_strategy())
    body = case.body if isinstance(case.body, (dict, list)) else {}
    paths = list(_leaves(body))
    for _ in range(data.draw(st.integers(1, 3))):
        path = data.draw(st.sampled_from(paths))
        body = _replace(body, path, data.draw(ODD))
        paths = list(_leaves(body))
    if data.draw(st.booleans()):  # an odd key as well
        body = (
            {**body, data.draw(st.sampled_from(["\ud800", "\x00", "drive.\u202e"])): data.draw(ODD)}
            if isinstance(body, dict)
            else body
        )
    raw = json.dumps(body).replace("1e+300", "1e309").encode("utf-8", "surrogatepass")
    path = case.formatted_path
    with TestClient(APP, base_url="http://localhost") as client:
        response = client.post(path, content=raw, headers={"content-type": "application/json"})
    assert response.status_code < 500, (path, raw[:300], response.text[:500])
    text = response.content.decode("utf-8")  # valid UTF-8

    def refuse(token):
        raise AssertionError(f"non-standard JSON token {token} in the answer")

    json.loads(text, parse_constant=refuse)
