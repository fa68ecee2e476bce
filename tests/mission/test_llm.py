"""The LLM interpreter against a local OpenAI-compatible server started here (127.0.0.1 only):
good, malformed, truncated and schema-violating answers, refusal of response_format, timeouts."""

from __future__ import annotations

import json
from collections.abc import Iterator

import pytest

from app.config import Settings
from app.errors import GroundingError
from app.mission import build_interpreter
from app.mission.llm import LLMInterpreter, validate_answer
from tests.mission.fake_llm import FakeServer, chat, serve


@pytest.fixture
def server() -> Iterator[FakeServer]:
    yield from serve()


GOOD = {"tasks": [
    {"id": "collect_water", "kind": "collect_water", "target_class": "water"},
    {"id": "suppress_fire", "kind": "suppress", "target_class": "fire", "pair_with": "collect_water"},
], "avoid": ["smoke"], "return_home": True}


def interpreter(server: FakeServer, **kw) -> LLMInterpreter:
    return LLMInterpreter(base_url=server.url, model="test-model", api_key="k", timeout_s=kw.pop("timeout_s", 5.0),
                          max_retries=kw.pop("max_retries", 2), **kw)


def test_structured_answer_is_validated_and_accounted(server):
    server.script = [(200, chat(json.dumps(GOOD)), 0)]
    llm = interpreter(server)
    spec = llm.interpret("Collect water before suppressing the fires; avoid smoke.", scene_classes=["fire", "water"])
    assert [t.id for t in spec.tasks] == ["collect_water", "suppress_fire"] and spec.avoid == ["smoke"]
    assert spec.tasks[1].capabilities == ["water_tank"]  # inferred when the model leaves them out
    request = server.requests[0]
    assert request["path"] == "/v1/chat/completions" and request["auth"] == "Bearer k"
    assert request["body"]["response_format"]["type"] == "json_schema"
    assert "fire, water" in request["body"]["messages"][0]["content"]
    usage = llm.usage()
    assert (usage["calls"], usage["total_tokens"]) == (1, 160) and usage["latency_s"] > 0


@pytest.mark.parametrize("bad, error_word", [
    ("{\"tasks\": [ {\"id\": \"a\", ", "JSON"),  # malformed
    (json.dumps({"tasks": [{"id": "a", "kind": "dance", "target_class": "fire"}]}), "kind"),  # schema violation
    (json.dumps({"tasks": [{"id": "a", "kind": "visit", "target_class": "person", "after": ["zzz"]}]}), "zzz"),
    (json.dumps({"tasks": [{"id": "a", "kind": "visit"}]}), "target"),
    ("I am sorry, I cannot help with that.", "no JSON"),
])
def test_invalid_answers_are_fed_back_and_retried(server, bad, error_word):
    server.script = [(200, chat(bad), 0), (200, chat(json.dumps(GOOD)), 0)]
    llm = interpreter(server)
    spec = llm.interpret("Collect water before suppressing the fires.")
    assert len(spec.tasks) == 2
    feedback = server.requests[1]["body"]["messages"]
    assert feedback[-2] == {"role": "assistant", "content": bad}
    assert error_word.lower() in feedback[-1]["content"].lower()
    assert [c.outcome for c in llm.calls] == ["invalid_answer", "ok"]


def test_truncated_answer_is_retried(server):
    server.script = [(200, chat(json.dumps(GOOD)[:40], finish="length"), 0), (200, chat(json.dumps(GOOD)), 0)]
    llm = interpreter(server)
    llm.interpret("Collect water before suppressing the fires.")
    assert [c.outcome for c in llm.calls] == ["truncated", "ok"]
    assert "cut off" in server.requests[1]["body"]["messages"][-1]["content"]


def test_server_without_response_format_gets_json_in_text(server):
    fenced = "Here you go:\n```json\n" + json.dumps(GOOD) + "\n```"
    refused = (400, {"error": {"message": "response_format not supported"}}, 0)
    server.script = [refused, refused, (200, chat(fenced), 0), (200, chat(json.dumps(GOOD)), 0)]
    llm = interpreter(server, max_retries=0)  # the negotiation is not a retry
    assert len(llm.interpret("Collect water before suppressing the fires.").tasks) == 2
    assert server.requests[1]["body"]["response_format"]["type"] == "json_object"  # llama-cpp-python's dialect
    assert "properties" in server.requests[1]["body"]["response_format"]["schema"]
    assert "response_format" not in server.requests[2]["body"]
    assert [c.response_format for c in llm.calls] == ["json_schema", "json_object", "text"]
    assert [c.structured for c in llm.calls] == [True, True, False]
    llm.interpret("Collect water before suppressing the fires.")
    assert "response_format" not in server.requests[3]["body"]  # the dialect that worked is kept


def test_llama_cpp_python_dialect_is_schema_constrained(server):
    server.script = [(500, {"error": {"message": "('body', 'response_format', 'type'): Input should be 'text' or "
                                            "'json_object'"}}, 0),  # what llama-cpp-python 0.3.36 answers
                     (200, chat(json.dumps(GOOD)), 0)]
    llm = interpreter(server)
    llm.interpret("Collect water before suppressing the fires.")
    schema = server.requests[1]["body"]["response_format"]["schema"]
    assert schema["properties"]["tasks"]["maxItems"] == 16
    assert "uavs" not in schema["$defs"]["TaskSpec"]["properties"]  # an interpreter never assigns UAVs


def test_server_errors_and_timeouts_are_retried_then_reported(server):
    server.script = [(500, {"error": "busy"}, 0), (200, chat(json.dumps(GOOD)), 0.6)]
    llm = interpreter(server, timeout_s=0.3, max_retries=1)
    with pytest.raises(GroundingError) as err:
        llm.interpret("Collect water before suppressing the fires.")
    assert "2 attempts" in str(err.value)
    assert [c.outcome for c in llm.calls] == ["http_500", "timeout"]


def test_retries_are_bounded(server):
    server.script = [(200, chat("nope"), 0)] * 5
    llm = interpreter(server, max_retries=2)
    with pytest.raises(GroundingError):
        llm.interpret("Collect water.")
    assert len(server.requests) == 3


def test_settings_select_the_llm_backend(server):
    server.script = [(200, chat(json.dumps(GOOD)), 0)]
    settings = Settings(interpreter_backend="llm", llm_base_url=server.url, llm_model="m", llm_timeout_s=5)
    llm = build_interpreter(settings)
    assert isinstance(llm, LLMInterpreter) and len(llm.interpret("x").tasks) == 2
    assert server.requests[0]["auth"] is None  # no key configured


def test_validate_answer_accepts_prose_around_json():
    spec = validate_answer("Sure! " + json.dumps(GOOD) + " Let me know.")
    assert spec.tasks[1].pair_with == "collect_water"
