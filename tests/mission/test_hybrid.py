"""The hybrid interpreter against a local OpenAI-compatible server: the rules read what they can, the model
only the sentences they refuse, the rules' vocabulary vets its answer, and a failing model leaves the rules'
error standing."""

from __future__ import annotations

import json
from collections.abc import Iterator

import pytest

from app.config import Settings
from app.domain.mission import MissionSpec, TaskSpec
from app.domain.semantic import SemanticMap
from app.errors import GroundingError
from app.mission.hybrid import HybridInterpreter, vet
from app.mission.llm import LLMInterpreter
from app.mission.rules import RulesInterpreter
from app.mission.segmentation import sentence_texts
from app.services.backends import build_backends, interpreter_for
from tests.mission.fake_llm import FakeServer, chat, serve


@pytest.fixture
def server() -> Iterator[FakeServer]:
    yield from serve()


# the rules refuse this construction (a modal passive, "The roof of the depot should be photographed.", is read by
# the rules since session 10; "is to be" is not)
PASSIVE = "The roof of the depot is to be photographed."
ROOF = {"tasks": [{"id": "photograph_roof", "kind": "photograph", "target_class": "roof"}], "avoid": [],
        "return_home": True}


def hybrid(server: FakeServer, **kw) -> HybridInterpreter:
    llm = LLMInterpreter(base_url=server.url, model="m", timeout_s=kw.pop("timeout_s", 5.0),
                         max_retries=kw.pop("max_retries", 1))
    return HybridInterpreter(RulesInterpreter(), llm)


def keys(spec: MissionSpec) -> list[str]:
    return sorted(f"{t.kind.value}:{t.target_class}" for t in spec.tasks)


def test_the_rules_alone_cannot_place_the_passive():
    with pytest.raises(GroundingError):
        RulesInterpreter().interpret(PASSIVE)
    reading = RulesInterpreter().read(f"Inspect the bridge. {PASSIVE}")  # read, the passive only ignored
    assert keys(reading.spec) == ["inspect:bridge"] and "ignored 'photographed'" in reading.warnings


def test_rules_reading_needs_no_model(server):
    h = hybrid(server)
    spec = h.interpret("Inspect the bridge, then come home.")
    assert keys(spec) == ["inspect:bridge"] and server.requests == []
    assert h.usage()["calls"] == 0 and h.usage()["rules_only"] == 1


def test_hybrid_fixes_a_rules_failure_sending_only_that_sentence(server):
    server.script = [(200, chat(json.dumps(ROOF)), 0)]
    h = hybrid(server)
    reading = h.read(f"Inspect the bridge. {PASSIVE}")
    assert keys(reading.spec) == ["inspect:bridge", "photograph:roof"]
    assert len(server.requests) == 1
    sent = server.requests[0]["body"]["messages"]
    assert sent[-1]["content"] == PASSIVE  # only the sentence the rules could not place
    assert "inspect_bridge" in sent[0]["content"]  # told what the rest of the mission holds
    assert any("read by the language model" in w for w in reading.warnings)
    roof = next(t for t in reading.spec.tasks if t.kind.value == "photograph")
    assert roof.capabilities == ["camera"] and roof.source == PASSIVE and roof.after == []
    assert h.last.route == "llm" and h.last.accepted == 1


def test_a_reused_id_is_fed_back_and_order_needs_words(server):
    reused = {"tasks": [{"id": "inspect_bridge", "kind": "photograph", "target_class": "roof",
                         "after": ["inspect_bridge"]}]}
    fixed = {"tasks": [{"id": "photograph_roof", "kind": "photograph", "target_class": "roof",
                        "after": ["inspect_bridge"]}]}
    server.script = [(200, chat(json.dumps(reused)), 0), (200, chat(json.dumps(fixed)), 0)] * 2
    h = hybrid(server)
    spec = h.interpret("Inspect the bridge. Then the roof of the depot should be photographed.")
    assert "already in the mission" in server.requests[1]["body"]["messages"][-1]["content"]
    roof = next(t for t in spec.tasks if t.kind.value == "photograph")
    assert roof.after == ["inspect_bridge"]  # "Then" says so
    spec = h.interpret(f"Inspect the bridge. {PASSIVE}")
    roof = next(t for t in spec.tasks if t.kind.value == "photograph")
    assert roof.after == []  # a new sentence without an order word starts unordered


@pytest.mark.parametrize("answer, dropped", [
    ({"tasks": [{"id": "p", "kind": "photograph", "target_class": "helicopter"}]}, "helicopter"),  # not in the words
    ({"tasks": [{"id": "p", "kind": "suppress", "target_class": "roof"}]}, "suppress"),  # no word for the kind
])
def test_an_answer_the_words_do_not_back_is_rejected_and_the_rules_error_stands(server, answer, dropped):
    server.script = [(200, chat(json.dumps(answer)), 0)]
    h = hybrid(server)
    with pytest.raises(GroundingError) as err:
        h.interpret(PASSIVE)
    assert err.value.where == "instruction"
    assert "could not understand" in err.value.message and "did not match the words" in err.value.message
    assert h.last.route == "refused" and h.last.rejected == 1


@pytest.mark.parametrize("text, answer", [
    ("Frobnicate every glorp.", {"tasks": [{"id": "i", "kind": "inspect", "target_class": "glorp"}]}),
    ("Take care of the problem near the gate.", {"tasks": [{"id": "d", "kind": "deliver", "target_class": "gate"}]}),
    ("Blorp the zindles near the road, then come home.",
     {"tasks": [{"id": "v", "kind": "visit", "target_class": "zindle", "qualifiers": ["near:road"]}]}),
])
def test_unreadable_instructions_stay_refused_whatever_the_model_says(server, text, answer):
    server.script = [(200, chat(json.dumps(answer)), 0)]
    with pytest.raises(GroundingError) as err:
        hybrid(server).interpret(text)
    assert "could not understand" in err.value.message


def test_garbage_answers_are_retried_then_the_rules_error_stands(server):
    server.script = [(200, chat("lol no"), 0), (200, chat('{"tasks": [{"id": '), 0)]
    h = hybrid(server, max_retries=1)
    with pytest.raises(GroundingError) as err:
        h.interpret(PASSIVE)
    rules_message = pytest.raises(GroundingError, RulesInterpreter().interpret, PASSIVE).value.message
    assert err.value.message.startswith(rules_message) and "gave no valid answer" in err.value.message
    assert "lol" not in err.value.message  # the model's words are logged, not shown
    assert [c.outcome for c in h.llm.calls] == ["invalid_answer", "invalid_answer"]


def test_timeout_leaves_the_rules_error(server):
    server.script = [(200, chat(json.dumps(ROOF)), 0.5)]
    h = hybrid(server, timeout_s=0.2, max_retries=0)
    with pytest.raises(GroundingError) as err:
        h.interpret(PASSIVE)
    assert "could not understand" in err.value.message and "timed out" in err.value.message
    assert h.usage()["llm_failed"] == 1 and [c.outcome for c in h.llm.calls] == ["timeout"]


def test_unreachable_endpoint_leaves_the_rules_error():
    llm = LLMInterpreter(base_url="http://127.0.0.1:9/v1", model="m", timeout_s=1, max_retries=0)
    with pytest.raises(GroundingError) as err:
        HybridInterpreter(RulesInterpreter(), llm).interpret(PASSIVE)
    assert "could not be reached" in err.value.message and err.value.where == "instruction"


def test_token_accounting_over_sentences_and_retries(server):
    wants = {"tasks": [{"id": "inspect_silo", "kind": "inspect", "target_class": "silo"}]}
    server.script = [
        (200, chat("not json", prompt=300, completion=7), 0),  # fed back, retried
        (200, chat(json.dumps(ROOF), prompt=340, completion=30), 0),
        (200, chat(json.dumps(wants), prompt=310, completion=28), 0),
    ]
    h = hybrid(server, max_retries=1)
    spec = h.interpret(f"Inspect the bridge. {PASSIVE} The silo is to be inspected.")
    assert keys(spec) == ["inspect:bridge", "inspect:silo", "photograph:roof"]
    usage = h.usage()
    assert (usage["calls"], usage["prompt_tokens"], usage["completion_tokens"], usage["total_tokens"]) == (
        3, 950, 65, 1015)
    assert usage["llm_sentences"] == 2 and usage["llm_tasks_kept"] == 2
    assert [c["outcome"] for c in usage["per_call"]] == ["invalid_answer", "ok", "ok"]


def test_vet_keeps_only_what_the_words_say():
    spec = MissionSpec(tasks=[
        TaskSpec(id="a", kind="photograph", target_class="roof", count=3, capabilities=["thermal_camera"],
                 qualifiers=["near:depot", "damaged"], priority=9, required=False, uavs=["BigDrone_1"]),
    ], avoid=["smoke"], return_home=False)
    out = vet(spec, "The roof by the depot should be photographed.")
    task = out.tasks[0]
    assert task.count is None and task.capabilities == ["camera"] and task.qualifiers == ["near:depot"]
    assert task.priority == 0 and task.required is True and task.uavs is None
    assert out.avoid == [] and out.return_home is True and len(out.warnings) >= 4
    said = vet(spec, "Urgent: the 3 damaged roofs by the depot should be photographed with the IR camera if "
                     "possible; keep clear of the smoke and stay on station.")
    task = said.tasks[0]
    assert task.count == 3 and task.capabilities == ["thermal_camera"] and sorted(task.qualifiers) == [
        "damaged", "near:depot"]
    assert task.priority == 9 and task.required is False and said.avoid == ["smoke"] and said.return_home is False


def test_an_open_class_is_kept_when_its_words_are_in_the_text():
    spec = MissionSpec(tasks=[TaskSpec(id="a", kind="inspect", target_class="wind_turbine")])
    assert [t.target_class for t in vet(spec, "The wind turbines need inspecting.").tasks] == ["wind_turbine"]
    assert vet(spec, "The pylons need inspecting.").tasks == []


def test_reports_with_task_verbs_are_not_sent_to_the_model(server):
    text = "Inspect the bridge. Someone's sprayed graffiti all over it. It's getting dark."
    assert keys(hybrid(server).interpret(text)) == ["inspect:bridge"] and server.requests == []


def test_sentence_texts_keep_decimals():
    assert sentence_texts("Scan at 10.5 m. Then inspect; come home!") == ["Scan at 10.5 m.", "Then inspect;",
                                                                           "come home!"]


def test_settings_select_hybrid_at_the_composition_root(server):
    server.script = [(200, chat(json.dumps(ROOF)), 0)]
    settings = Settings(interpreter_backend="hybrid", llm_base_url=server.url, llm_timeout_s=5, llm_max_retries=0)
    assert isinstance(interpreter_for(settings), HybridInterpreter)
    backends = build_backends(settings)
    assert isinstance(backends.interpreter, HybridInterpreter)
    empty = SemanticMap(objects=[])
    spec = backends.interpret(PASSIVE, semantic_map=empty, avoid=[], return_home=True)
    assert keys(spec) == ["photograph:roof"]
    with pytest.raises(GroundingError) as err:  # the model's script is spent: HTTP 500, the rules' error stands
        backends.interpret("Frobnicate every glorp.", semantic_map=empty, avoid=[], return_home=True)
    assert err.value.where == "instruction" and "Frobnicate" in err.value.message
    assert backends.interpreter.usage()["calls"] == 2


def test_the_real_server_benchmark_accounts_against_a_fake_endpoint(server, tmp_path, capsys):
    """benchmarks/bench_language_llm.py with --base-url (no server started): the summary adds up."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_language_llm.py"
    spec = importlib.util.spec_from_file_location("bench_language_llm", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    server.script = [(200, chat(json.dumps(ROOF), prompt=200, completion=20), 0)] * 40
    out = tmp_path / "llm.json"
    assert bench.main(["--base-url", server.url, "--cases", "3", "--unreadable", "2", "--retries", "0",
                       "--json", str(out)]) == 0
    results = json.loads(out.read_text())
    llm, hyb = results["llm"]["summary"], results["hybrid"]["summary"]
    assert llm["calls"] == 5 and llm["prompt_tokens"] == 1000 and llm["completion_tokens"] == 100
    assert llm["valid_answers"] == 5 and llm["unreadable_refused"] == 0  # the bare LLM accepts anything valid
    assert hyb["unreadable_refused"] == 2  # the vetting rejects the roof for nonsense words
    assert hyb["calls"] == hyb["hybrid"]["llm_sentences"] and hyb["tracebacks"] == 0
    assert "schema-valid" in capsys.readouterr().out
