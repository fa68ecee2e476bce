"""One table each for the priority and the return / no-return phrases (lexicon.py); the tolerant reader's views
(reader_vocab.py) are derived from them, less the phrases named as read by one reader only."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from app.mission import lexicon as L
from app.mission import reader_vocab as V
from app.mission.rules import RulesInterpreter

ROOT = Path(__file__).resolve().parents[2]


def test_priority_views_are_the_table_less_the_named_exclusions():
    assert {" ".join(p): v for p, v in L.PRIORITY.items()} == L.PRIORITY_PHRASES
    assert V.PRIORITY_PHRASES == {p: v for p, v in L.PRIORITY_PHRASES.items() if p not in L.STRICT_ONLY_PRIORITY}
    assert L.STRICT_ONLY_PRIORITY <= set(L.PRIORITY_PHRASES)  # an exclusion names a phrase of the table


def test_return_views_are_the_tables_less_the_named_exclusions():
    for table, strict, tolerant in ((L.RETURN_TABLE, L.RETURN_PHRASES, V.RETURN_PHRASES),
                                    (L.NO_RETURN_TABLE, L.NO_RETURN_PHRASES, V.NO_RETURN_PHRASES)):
        assert len(set(table)) == len(table)
        assert [" ".join(p) for p in strict] == [p for p in table if p not in L.TOLERANT_ONLY_RETURN]
        assert list(tolerant) == [p for p in table if p not in L.STRICT_ONLY_RETURN]
    assert not set(L.RETURN_TABLE) & set(L.NO_RETURN_TABLE)
    both = set(L.RETURN_TABLE) | set(L.NO_RETURN_TABLE)
    assert L.STRICT_ONLY_RETURN <= both and L.TOLERANT_ONLY_RETURN <= both
    assert not L.STRICT_ONLY_RETURN & L.TOLERANT_ONLY_RETURN  # every phrase is read by at least one reader


def test_a_phrase_added_to_a_table_reaches_the_tolerant_reader():
    """In a fresh interpreter: a made-up phrase added to each lexicon table shows in reader_vocab and in the tolerant
    reader's compiled tables, and an excluded phrase does not."""
    code = """
import importlib
from app.mission import lexicon as L, reader_vocab as V, reader_phrases as P
L.PRIORITY_PHRASES["zorp pronto"] = 8
L.RETURN_TABLE += ("zorp off home",)
L.NO_RETURN_TABLE += ("zorp about",)
L.STRICT_ONLY_RETURN = L.STRICT_ONLY_RETURN | {"zorp about"}
importlib.reload(V)
P._tables.cache_clear()
t = P._tables()
assert V.PRIORITY_PHRASES["zorp pronto"] == 8 and t["priority"][("zorp", "pronto")] == 8
assert "zorp off home" in V.RETURN_PHRASES and ("zorp", "off", "home") in t["ret"]
assert "zorp about" not in V.NO_RETURN_PHRASES and ("zorp", "about") not in t["no_return"]
assert "zorp" in t["vocab"]
print("derived")
"""
    out = subprocess.run([sys.executable, "-c", code], check=False, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "derived"


RULES = RulesInterpreter()


@pytest.mark.parametrize("text, priority", [
    ("Inspect the mast, highest priority.", 9), ("Inspect the roof, no rush.", 1),
    ("Photograph the pylon with high priority.", 8),
    # words the tolerant reader does not read as a priority stay none where the strict grammar reads none
    ("Deliver the first aid kit to the hut.", 0), ("Photograph the emergency exit.", 0),
])
def test_priority_phrases_of_the_one_table(text, priority):
    assert {t.priority for t in RULES.interpret(text).tasks} == {priority}


@pytest.mark.parametrize("text, home", [
    ("Inspect the roof and stay aloft.", False), ("Inspect the roof and then loiter.", False),
    ("Inspect the roof and hold position.", False), ("Inspect the roof, then pop back.", True),
    ("Inspect the roof and don't return.", False),
])
def test_return_phrases_of_the_one_tables(text, home):
    assert RULES.interpret(text).return_home is home
