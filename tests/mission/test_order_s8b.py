"""A dash between a statement and a request (session 8b, issue 12). Sentences of my own."""

from app.mission.rules import RulesInterpreter


def _tasks(text: str) -> list[tuple[str, str | None]]:
    return [(t.kind.value, t.target_class) for t in RulesInterpreter().interpret(text).tasks]


def test_a_request_after_a_dash_finds_its_pronoun_in_the_statement() -> None:
    assert _tasks("The gate on the north track is hanging off - could you take a look at it and the cattle grid?") \
        == [("inspect", "gate"), ("inspect", "cattle_grid")]
    assert _tasks("A kite is tangled in the lamp post - can you photograph it please?") == [("photograph", "kite")]


def test_the_same_text_with_a_full_stop_reads_the_same() -> None:
    dash = "The gate on the north track is hanging off - could you take a look at it?"
    assert _tasks(dash) == _tasks(dash.replace(" - could", ". Could"))


def test_a_task_noun_a_place_preposition_names_is_a_place() -> None:
    assert _tasks("Hikers were seen heading into the desert wash. Could you find them?") == [("scan", "person")]
    assert ("scan", "hay_bale") in _tasks("Drop the kit at the shed. Then I'd like a thermal pass over the hay bales.")
