"""Property-based fuzzing of the OpenAPI schema: no input makes the API answer 5xx.

Schemathesis generates the requests from the app's own OpenAPI document, operation by
operation; Hypothesis drives and shrinks them.
"""
import tempfile

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings as hyp_settings
from hypothesis import strategies as st

from service.api.main import create_app
from service.settings import Settings

_DATA = tempfile.mkdtemp(prefix="snoflo-fuzz-")
APP = create_app(Settings(data_dir=_DATA, max_queued=100_000))
SCHEMA = schemathesis.openapi.from_asgi("/openapi.json", APP)
OPERATIONS = {op.label: op for op in (r.ok() for r in SCHEMA.get_all_operations())}


def test_every_route_is_fuzzed():
    assert {"POST /runs", "GET /runs/{run_id}", "POST /sweeps", "GET /sweeps/{sweep_id}/table",
            "POST /runs/{run_id}/resume", "GET /health"} <= set(OPERATIONS)


@pytest.mark.parametrize("label", sorted(OPERATIONS))
@hyp_settings(max_examples=60, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(data=st.data())
def test_no_server_errors(label, data):
    case = data.draw(OPERATIONS[label].as_strategy())
    response = case.call()
    assert response.status_code < 500, (case.method, case.formatted_path, response.text[:500])
