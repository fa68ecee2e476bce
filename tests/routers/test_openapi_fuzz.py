"""Fuzzing the OpenAPI schema (schemathesis strategies driven by hypothesis) with authentication on (an
admin key, so every operation is reached): whatever the schema admits is never a 500. Bounded: 15 examples per operation (~200 requests), against a real server so
lifespan and middleware are the production ones.

(schemathesis' own pytest plugin is not used: ``from_fixture`` breaks on pytest 9.)
"""

from __future__ import annotations

import pytest

schemathesis = pytest.importorskip("schemathesis")
import httpx
from hypothesis import HealthCheck, given, settings

from tests.routers.conftest import auth, running_server, yard_body

pytestmark = pytest.mark.slow
EXAMPLES_PER_OPERATION = 15


def test_no_operation_answers_500(tmp_path):
    failures: list[str] = []
    statuses: dict[int, int] = {}
    calls = 0
    with running_server(tmp_path / "data") as base:
        # Half the cases that name a mission get a real one, so execution and events are fuzzed past the 404.
        real_id = httpx.post(f"{base}/missions", json=yard_body(), timeout=30, headers=auth()).json()["id"]
        schema = schemathesis.openapi.from_url(f"{base}/openapi.json", headers=auth("viewer"))  # api_docs=viewer
        operations = [result.ok() for result in schema.get_all_operations()]
        assert len(operations) >= 10
        for operation in operations:

            @given(case=operation.as_strategy())
            @settings(max_examples=EXAMPLES_PER_OPERATION, deadline=None, derandomize=True, database=None,
                      suppress_health_check=list(HealthCheck))
            def fuzz(case) -> None:
                nonlocal calls
                calls += 1
                if case.path_parameters and "mission_id" in case.path_parameters and calls % 2:
                    case.path_parameters["mission_id"] = real_id
                # schemathesis fills the security schemes with random keys: the fuzz sends the real one instead
                case.headers = {k: v for k, v in (case.headers or {}).items()
                                if k.lower() not in ("x-api-key", "authorization")}
                response = case.call(base_url=base, timeout=30, headers=auth("admin"))
                statuses[response.status_code] = statuses.get(response.status_code, 0) + 1
                if response.status_code >= 500:
                    failures.append(f"{case.method} {case.formatted_path}: {response.status_code} {response.text[:300]}")

            fuzz()
    assert calls >= 100 and not failures, "\n".join(failures[:10])
    assert statuses.get(401, 0) + statuses.get(403, 0) < calls // 10, statuses  # the key gets the fuzz past auth
