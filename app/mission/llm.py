"""The LLM interpreter: an OpenAI-compatible chat endpoint answers with a MissionSpec as JSON.

Structured output (``response_format: json_schema``) when the server supports it, JSON in
the text otherwise. Every answer is validated (schema, references, targets); an invalid or
truncated one is fed back with the error for a bounded number of retries. Each HTTP call
is accounted (tokens, latency) for the paper's Table IV. Off by default (settings).
"""

from __future__ import annotations

import json
import re
import time
from collections.abc import Collection, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import httpx
from pydantic import ValidationError

from app.config import Settings
from app.domain.mission import MissionSpec
from app.domain.tasks import TaskKind
from app.errors import GroundingError
from app.mission.capabilities import CAPABILITY_TABLE, infer_capabilities

EXAMPLE_INSTRUCTION = "Collect water from the pond before suppressing the three fires, avoid the smoke and return home."
EXAMPLE_ANSWER = {
    "tasks": [
        {"id": "collect_water", "kind": "collect_water", "target_class": "water", "name": "pond",
         "capabilities": ["water_tank"]},
        {"id": "suppress_fire", "kind": "suppress", "target_class": "fire", "count": 3,
         "capabilities": ["water_tank"], "pair_with": "collect_water"},
    ],
    "avoid": ["smoke"],
    "return_home": True,
}


#: response_format dialects, tried in this order until the server takes one
_FORMATS = ("json_schema", "json_object", "text")


class AnswerError(ValueError):
    """The model's answer is not a usable mission spec; the message is fed back to it."""


@dataclass
class LLMCall:
    """One HTTP call to the endpoint."""

    attempt: int
    latency_s: float
    prompt_tokens: int = 0
    completion_tokens: int = 0
    total_tokens: int = 0
    structured: bool = True
    response_format: str = "json_schema"  # json_schema | json_object | text
    outcome: str = "ok"  # ok | invalid_answer | truncated | http_<status> | timeout | transport_error
    error: str | None = None


#: TaskSpec fields an interpreter never fills (UAV assignment, service and payload figures, provenance)
_NOT_ASKED = ("uavs", "service_time_s", "service_energy", "payload_kg", "patch_size_m", "source")


def answer_schema(max_tasks: int = 16) -> dict[str, Any]:
    """The JSON schema sent as ``response_format``: :class:`MissionSpec` without the fields an interpreter never
    fills, with 1 to ``max_tasks`` tasks (a grammar-constrained small model otherwise answers ``{}`` or repeats
    one task until the token limit) that each name a target class (which may be null).
    Answers are still validated against the full :class:`MissionSpec`."""
    schema = MissionSpec.model_json_schema()
    task = schema["$defs"]["TaskSpec"]
    for name in _NOT_ASKED:
        task["properties"].pop(name, None)
    schema["properties"]["tasks"].update(minItems=1, maxItems=max_tasks)
    schema["required"] = ["tasks"]  # else a grammar-constrained small model answers {} (measured: Gemma 3 270M)
    task["required"] = sorted({*task.get("required", []), "id", "kind", "target_class"})
    return schema


def system_prompt(scene_classes: Collection[str] | None, existing_ids: Sequence[str],
                  context: str | None = None) -> str:
    capabilities = sorted({c for caps in CAPABILITY_TABLE.values() for c in caps})
    lines = [
        "You turn a UAV-team mission, written by an operator, into a JSON mission specification.",
        "Only semantic structure: never assign UAVs, never plan routes. Answer with one JSON object only.",
        f"Task kinds: {', '.join(k.value for k in TaskKind)}.",
        f"Capabilities: {', '.join(capabilities)} (use only what the task needs).",
        ("One task per verb and object class. target_class is an ontology class (person, vehicle, building, roof, "
         "rack, solar_panel, crop_field, vegetation, water, fire, smoke, debris, damaged_structure, bridge, box, "
         "table, landing_pad, loading_dock, shed, ...); name keeps the operator's word when it is more specific "
         "('battery', 'office', 'pond'). count only when a number is said; qualifiers such as reachable, damaged, "
         "near:<class>, on:<class>, in:<class>."),
        ("Relations: 'after' lists task ids that must finish first (then, before, after). pair_with couples a "
         "delivery to its pickup, and a fire suppression to its water collection (the same UAV, that one first)."),
        ("priority 0-10 (urgent ~8), required false for 'if possible' / optional. avoid lists classes to fly around. "
         "return_home false only when the operator says not to return. position [x, y] metres for an explicit point."),
        f"Example: {EXAMPLE_INSTRUCTION!r} -> {json.dumps(EXAMPLE_ANSWER)}",
    ]
    if scene_classes:
        lines.append(f"Classes on this map: {', '.join(sorted(set(scene_classes)))}.")
    if existing_ids:
        lines.append(f"Task ids already in the mission (do not reuse; you may refer to them): {', '.join(existing_ids)}.")
    if context:
        lines.append(f"This text is one part of a longer mission whose other parts are already read ({context}): "
                     "answer only for this part.")
    return "\n".join(lines)


def extract_json(content: str) -> Any:
    """The JSON object in an answer: bare, fenced (```json ... ```) or embedded in prose."""
    text = content.strip()
    fenced = re.search(r"```(?:json)?\s*(.*?)```", text, re.DOTALL)
    if fenced:
        text = fenced.group(1).strip()
    start, end = text.find("{"), text.rfind("}")
    if start < 0 or end <= start:
        raise AnswerError("no JSON object in the answer")
    try:
        return json.loads(text[start : end + 1])
    except json.JSONDecodeError as exc:
        raise AnswerError(f"invalid JSON at character {exc.pos}: {exc.msg}") from None


def validate_answer(
    content: str | None,
    *,
    finish_reason: str | None = None,
    existing_ids: Sequence[str] = (),
    capability_table: Mapping[tuple[str, str], Sequence[str]] | None = None,
) -> MissionSpec:
    """A validated mission spec from one answer, or :class:`AnswerError` saying what is wrong with it."""
    if finish_reason == "length":
        raise AnswerError("the answer was cut off (token limit); answer with a shorter JSON object")
    if not content:
        raise AnswerError("the answer was empty")
    data = extract_json(content)
    if isinstance(data, dict) and "tasks" not in data and "mission" in data:
        data = data["mission"]
    try:
        spec = MissionSpec.model_validate(data)
    except ValidationError as exc:
        problems = "; ".join(f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']}" for e in exc.errors()[:8])
        raise AnswerError(f"does not match the schema: {problems}") from None
    ids = [t.id for t in spec.tasks]
    if len(set(ids)) != len(ids):
        raise AnswerError("task ids must be unique")
    reused = sorted(set(ids) & set(existing_ids))
    if reused:
        raise AnswerError(f"task ids already in the mission: {', '.join(reused)}; choose new ones")
    known = set(ids) | set(existing_ids)
    for task in spec.tasks:
        for ref in [*task.after, *([task.pair_with] if task.pair_with else [])]:
            if ref not in known:
                raise AnswerError(f"task {task.id!r} refers to unknown task {ref!r}")
        if task.target_class is None and task.object_ids is None and task.position is None:
            raise AnswerError(f"task {task.id!r} needs a target_class, object_ids or position")
    if not spec.tasks and not spec.avoid:
        raise AnswerError("no task in the answer")
    tasks = [
        t if t.capabilities is not None
        else t.model_copy(update={"capabilities": infer_capabilities(t.kind, t.target_class, capability_table)})
        for t in spec.tasks
    ]
    return spec.model_copy(update={"tasks": tasks})


class LLMInterpreter:
    """Mission interpreter over an OpenAI-compatible ``/chat/completions`` endpoint."""

    def __init__(
        self,
        *,
        base_url: str,
        model: str,
        api_key: str | None = None,
        timeout_s: float = 60.0,
        max_retries: int = 2,
        structured_output: bool = True,
        temperature: float = 0.0,
        max_tokens: int = 2048,
        max_tasks: int = 16,
        capability_table: Mapping[tuple[str, str], Sequence[str]] | None = None,
        transport: httpx.BaseTransport | None = None,
    ) -> None:
        self.base_url, self.model, self.api_key = base_url.rstrip("/"), model, api_key
        self.timeout_s, self.max_retries = timeout_s, max_retries
        self.structured_output, self.temperature, self.max_tokens = structured_output, temperature, max_tokens
        self.max_tasks = max_tasks
        self._format = _FORMATS[0] if structured_output else "text"
        self.capability_table = capability_table
        self.transport = transport
        self.calls: list[LLMCall] = []

    @classmethod
    def from_settings(cls, settings: Settings, **overrides: Any) -> LLMInterpreter:
        key = settings.llm_api_key.get_secret_value() if settings.llm_api_key else None
        options = dict(
            base_url=settings.llm_base_url, model=settings.llm_model, api_key=key, timeout_s=settings.llm_timeout_s,
            max_retries=settings.llm_max_retries, structured_output=settings.llm_structured_output,
            temperature=settings.llm_temperature, max_tokens=settings.llm_max_tokens,
        )
        return cls(**{**options, **overrides})

    def usage(self) -> dict[str, Any]:
        """Totals over every call so far (paper Table IV) and the calls themselves."""
        return {
            "calls": len(self.calls),
            "prompt_tokens": sum(c.prompt_tokens for c in self.calls),
            "completion_tokens": sum(c.completion_tokens for c in self.calls),
            "total_tokens": sum(c.total_tokens for c in self.calls),
            "latency_s": round(sum(c.latency_s for c in self.calls), 4),
            "per_call": [asdict(c) for c in self.calls],
        }

    def interpret(
        self, text: str, *, scene_classes: Collection[str] | None = None, existing_ids: Sequence[str] = (),
        context: str | None = None,
    ) -> MissionSpec:
        """Ask the model, validate, feed errors back; :class:`GroundingError` once the retries are spent.
        ``context``: what the rest of the mission already holds, when ``text`` is one part of it (hybrid)."""
        messages = [
            {"role": "system", "content": system_prompt(scene_classes, existing_ids, context)},
            {"role": "user", "content": text},
        ]
        headers = {"Authorization": f"Bearer {self.api_key}"} if self.api_key else {}
        last_error = "no attempt made"
        attempt = 0
        with httpx.Client(base_url=self.base_url, timeout=self.timeout_s, headers=headers,
                          transport=self.transport) as client:
            while attempt <= self.max_retries:
                fmt = self._format
                body: dict[str, Any] = {"model": self.model, "messages": messages, "temperature": self.temperature,
                                        "max_tokens": self.max_tokens}
                if fmt == "json_schema":  # OpenAI, vLLM, llama.cpp's llama-server
                    body["response_format"] = {"type": "json_schema", "json_schema": {
                        "name": "mission_spec", "schema": answer_schema(self.max_tasks), "strict": False}}
                elif fmt == "json_object":  # llama-cpp-python's server: a schema-constrained JSON object
                    body["response_format"] = {"type": "json_object", "schema": answer_schema(self.max_tasks)}
                else:
                    body["messages"] = [*messages[:-1], {**messages[-1], "content": messages[-1]["content"]
                                                         + "\n\nAnswer with the JSON object only."}]
                call = LLMCall(attempt=attempt, latency_s=0.0, structured=fmt != "text", response_format=fmt)
                self.calls.append(call)
                attempt += 1
                start = time.perf_counter()
                try:
                    response = client.post("/chat/completions", json=body)
                except httpx.TimeoutException:
                    call.latency_s = time.perf_counter() - start
                    call.outcome, call.error = "timeout", f"no answer within {self.timeout_s:g} s"
                    last_error = call.error
                    continue
                except httpx.HTTPError as exc:
                    call.latency_s = time.perf_counter() - start
                    call.outcome, call.error = "transport_error", f"{type(exc).__name__}: {exc}"
                    last_error = call.error
                    continue
                call.latency_s = time.perf_counter() - start
                if response.status_code >= 400:
                    call.outcome, call.error = f"http_{response.status_code}", response.text[:300]
                    last_error = f"HTTP {response.status_code}: {response.text[:200]}"
                    refused = response.status_code in (400, 422) or (
                        response.status_code == 500 and "response_format" in response.text)  # llama-cpp-python
                    if refused and fmt != "text":
                        # the server does not take this response_format: the next one (json_object with a
                        # schema, then JSON in the text), kept for later calls; a negotiation, not a retry.
                        # llama-cpp-python 0.3.36 answers a json_schema request with a 500 naming the field.
                        self._format = _FORMATS[_FORMATS.index(fmt) + 1]
                        attempt -= 1
                        continue
                    if response.status_code in (401, 403, 404):
                        raise GroundingError(f"the language model endpoint refused the request: {last_error}",
                                             where="interpreter") from None
                    continue
                content, finish = self._content(response, call)
                try:
                    spec = validate_answer(content, finish_reason=finish, existing_ids=existing_ids,
                                           capability_table=self.capability_table)
                except AnswerError as exc:
                    call.outcome = "truncated" if finish == "length" else "invalid_answer"
                    call.error = last_error = str(exc)
                    messages = [*messages, {"role": "assistant", "content": content or ""},
                                {"role": "user", "content": f"That answer is not valid: {exc}. "
                                                            "Reply with the corrected JSON object only."}]
                    continue
                return spec
        raise GroundingError(
            f"the language model gave no valid mission after {self.max_retries + 1} attempts: {last_error}",
            where="interpreter",
        )

    @staticmethod
    def _content(response: httpx.Response, call: LLMCall) -> tuple[str | None, str | None]:
        try:
            data = response.json()
            usage = data.get("usage") or {}
            call.prompt_tokens = int(usage.get("prompt_tokens") or 0)
            call.completion_tokens = int(usage.get("completion_tokens") or 0)
            call.total_tokens = int(usage.get("total_tokens") or call.prompt_tokens + call.completion_tokens)
            choice = data["choices"][0]
            return choice["message"].get("content"), choice.get("finish_reason")
        except (ValueError, KeyError, IndexError, TypeError, AttributeError):
            return response.text, None  # not the chat-completions shape: validated as text, fed back if useless
