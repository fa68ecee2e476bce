"""Word classes from a real lexicon: lemminflect's English lemma tables (offline, shipped with the package).

The readers ask one question of it: can this word be an adjective or a past participle? A word before a noun
that can be neither ("flood wall", "cargo containers", "spot fire") is part of the thing's name, never a filter
that picks some of them ("red cars", "parked vans", "mildewed vines").
"""

from __future__ import annotations

from functools import lru_cache


@lru_cache(maxsize=4096)
def word_classes(word: str) -> frozenset[str]:
    """The universal POS tags lemminflect's dictionary knows ``word`` under (empty: not in the dictionary)."""
    from lemminflect import getAllLemmas  # loads its tables on first use (~1 s, once per process)

    return frozenset(getAllLemmas(word.lower()))


@lru_cache(maxsize=4096)
def can_describe(word: str) -> bool:
    """True when ``word`` can be an adjective, or an -ed/-en form of a verb ('parked', 'fallen'); True as well for
    a word the dictionary does not know (nothing is taken away on a guess)."""
    classes = word_classes(word)
    if not classes or "ADJ" in classes:
        return True
    if "VERB" in classes and word.endswith(("ed", "en")):
        from lemminflect import getAllLemmas

        return any(lemma != word for lemma in getAllLemmas(word, upos="VERB").get("VERB", ()))
    return False


def noun_only(word: str) -> bool:
    """A known noun that can be neither an adjective nor a participle: a noun modifier ('flood', 'cargo')."""
    return "NOUN" in word_classes(word) and not can_describe(word)


def verb_only(word: str) -> bool:
    """A word the dictionary knows only as a verb, and not as a participle ('come'): never a modifier."""
    return word_classes(word) == frozenset({"VERB"}) and not can_describe(word)


def participle(word: str) -> bool | None:
    """True for a past form of a verb ('parked', 'stuck', 'mildewed'), False for a known word that is none,
    None for a word the dictionary does not know ('capsized' is not in it)."""
    classes = word_classes(word)
    if not classes:
        return None
    if "VERB" not in classes or word.endswith("ing"):
        return False
    from lemminflect import getAllLemmas

    return any(lemma != word for lemma in getAllLemmas(word, upos="VERB").get("VERB", ()))


def adverb(word: str) -> bool:
    """A word the dictionary knows as an adverb and not as a noun ('closely', 'carefully')."""
    classes = word_classes(word)
    return "ADV" in classes and "NOUN" not in classes


@lru_cache(maxsize=4096)
def verb_lemmas(word: str) -> tuple[str, ...]:
    """The base verbs lemminflect's dictionary gives for ``word`` ('reading' -> ('read',)); empty if unknown."""
    from lemminflect import getAllLemmas

    return tuple(getAllLemmas(word.lower(), upos="VERB").get("VERB", ()))


@lru_cache(maxsize=4096)
def noun_lemmas(word: str) -> tuple[str, ...]:
    """The singular nouns lemminflect's dictionary gives for ``word`` ('calves' -> ('calf',)); empty if unknown."""
    from lemminflect import getAllLemmas

    return tuple(getAllLemmas(word.lower(), upos="NOUN").get("NOUN", ()))


@lru_cache(maxsize=2048)
def verb_inflections(verb: str) -> dict[str, tuple[str, ...]]:
    """The inflections of a base verb from lemminflect's tables ('take' -> s: takes, ing: taking, ed: took, taken),
    by its spelling rules for a verb it lacks ('lidar' -> lidars, lidaring, lidared). Keys: base, s, ing, ed
    (past tense and past participle)."""
    from lemminflect import getAllInflections, getAllInflectionsOOV

    tags = getAllInflections(verb, upos="VERB") or getAllInflectionsOOV(verb, upos="VERB")

    def of(*names: str) -> tuple[str, ...]:
        return tuple(dict.fromkeys(f for n in names for f in tags.get(n, ())))

    return {"base": (verb,), "s": of("VBZ"), "ing": of("VBG"), "ed": of("VBD", "VBN")}


def verb_form_set(phrase: str) -> set[str]:
    """Every inflection of a verb phrase's head, the rest of the phrase kept ('collect water' -> collects water, ...)."""
    head, _, rest = phrase.partition(" ")
    return {f"{form} {rest}".strip() for forms in verb_inflections(head).values() for form in forms}


@lru_cache(maxsize=4096)
def verb_participle(word: str) -> bool:
    """Whether ``word`` is a verb's participle in lemminflect's tables: its -ing form or its past participle
    ('drifting', 'sunken' is no verb form but 'split', 'blown', 'lost', 'capsized' are)."""
    from lemminflect import getAllInflections

    for lemma in verb_lemmas(word):
        tags = getAllInflections(lemma, upos="VERB")
        if word in tags.get("VBG", ()) or word in tags.get("VBN", ()):
            return True
    return False
