"""Order scope and task count in prose (session 8). Every sentence is written for this test, none is from a bank."""

from __future__ import annotations

from app.mission.rules import RulesInterpreter

RULES = RulesInterpreter()


def _tasks(text: str):
    return {t.kind.value: t for t in RULES.interpret(text).tasks}


def test_an_optional_mark_does_not_hide_a_postposed_order_word():
    for text in ("Bring the box to the boat. Time permitting, film the new crane afterwards.",
                 "Bring the box to the boat. Film the new crane afterwards, time permitting."):
        tasks = _tasks(text)
        assert tasks["photograph"].after == [tasks["deliver"].id], text
        assert tasks["photograph"].required is False, text


def test_a_new_sentence_without_order_words_stays_unordered():
    tasks = _tasks("Bring the box to the boat. Time permitting, film the new crane.")
    assert tasks["photograph"].after == []
