"""Answer a person who asks back for something they told the robot ("What's my name?"), with no model call.

Two ways, tried in order: a question about a kind of fact the rules keep (name,
pet, family, job, place, age, likes, ...) is answered from that fact; any other
short question about what they said ("Who is cooking tonight?") is answered
with the earlier statement of theirs that shares its content words, turned to
"you". Questions asking for advice ("What should I do with my dog?") or longer
than a few words are left to the model.
"""

from __future__ import annotations

import re

from botson.brain.memory_rules import PETS, RELATIVE_GROUPS, RELATIVES, kind_word
from botson.brain.memory_words import CATEGORIES, SAME_CATEGORY

MAX_QUESTION_WORDS = 12
"""Longer utterances say more than a question about a fact: the model answers them."""
_ASKS = re.compile(r"^(?:and |so |ok |okay |hey |botson,? |now,? |but )*(?:what|who|where|which|whats|how old|"
                   r"how many|do you|can you|could you|did i|remind me|remember|you remember|have i)\b")
_ADVICE = re.compile(r"\b(?:should|could|would|will|shall|can|might)\s+(?:i|we)\b|\bhow (?:do|can|should) i\b|"
                     r"\bwhat (?:do|did) you\b|\byour\b|\bwhat if\b")
"""Questions that want the model's thoughts, not a fact said back."""
_RECALL_CUE = re.compile(r"\b(?:remember|remind|again|recall|told you|did i (?:say|tell|mention)|i said|i told)\b")

_PET = "|".join(PETS)
_REL = "|".join(RELATIVES + RELATIVE_GROUPS)
QUESTIONS: list[tuple[str, re.Pattern[str]]] = [
    ("name", re.compile(r"\b(?:my name|what (?:i'm|i am) called|what am i called|who am i|who (?:are you|you're) "
                        r"talking (?:to|with)|what (?:do you|did i say to) call me|my first name|remember me)\b")),
    ("pet:", re.compile(rf"\bmy ({_PET})(?:'s|s')?\b")),
    ("family:", re.compile(rf"\bmy ({_REL})(?:'s|s')?\b")),
    ("job", re.compile(r"\b(?:job|profession|occupation|for (?:work|a living)|line of work|my work)\b|"
                       r"\bwhat (?:is it |exactly )?(?:do|did) i do\b(?! with| to| about)|"
                       r"\bwhat am i\b(?! called| from| doing| studying| learning| like)")),
    ("workplace", re.compile(r"\bwhere do i work\b")),
    ("from", re.compile(r"\b(?:where (?:am i|do i come|did i come|i'm) from|(?:country|city|town|place|where) "
                        r"(?:am i|i am|i'm|do i come|did i say i'm) from|where did i grow up|where was i born|"
                        r"my (?:home ?town|home country|country)|where i(?:'m| am) from)\b")),
    ("lives", re.compile(r"\b(?:where|city|town|country|place)\b.*\b(?:do i live|did i (?:move|say i live)|have i moved|"
                         r"i live|i moved)\b|\bwhere's my home\b")),
    ("age", re.compile(r"\b(?:how old am i|how old i am|my age)\b")),
    ("studies", re.compile(r"\b(?:what (?:\w+ )?(?:do|did) i study|what am i (?:studying|learning)|my (?:subject|studies))\b")),
    ("teaches", re.compile(r"\b(?:what|which) (?:\w+ )?(?:do|did) i teach\b")),
    ("plays", re.compile(r"\b(?:what|which) (?:\w+ )?(?:do|did) i play\b")),
    ("favourite:", re.compile(r"\bmy favou?rite (\w+)\b|\bwhat (\w+) do i (?:like|love|enjoy) (?:the )?(?:most|best)\b")),
    ("likes", re.compile(r"\bwhat (?:kind of |sort of |type of )?(?:\w+ )?(?:do|did) i (?:like|love|enjoy|say i like)\b")),
    ("doing", re.compile(r"\bwhat (?:are we|were we|am i|did i want to|did we say we'd) (?:doing|going to do|do)\b")),
]
"""(fact key or key prefix, question): a person asking back for a kind of fact the rules keep."""
FALLBACK_KEYS = {"favourite:": ("likes",), "job": ("workplace",), "likes": ("favourite:",), "lives": ("from",),
                 "from": ("lives",), "plays": ("likes",),
                 "teaches": ("job",)}
"""When the asked kind is not known, a near kind answers ('what food do I love most?' from 'likes')."""

_YOU = {"i": "you", "i'm": "you're", "i've": "you've", "i'd": "you'd", "i'll": "you'll", "my": "your",
        "mine": "yours", "me": "you", "am": "are", "we": "you", "we're": "you're", "we've": "you've", "our": "your",
        "myself": "yourself", "you": "me", "your": "my", "you're": "I'm"}
_I_FORMS = ("i", "i'm", "i've", "i'd", "i'll")
"""Always capitalised, so their capital says nothing about the start of a sentence."""
_STOP_WORDS = """a an the and or but so to of in on at for with from by about is are was were be been am do did does
have has had i i'm i've me my mine you your we our it it's that this what who whom where which when why how
again remember remind recall tell know name called say said told please can could would will botson robot
again also just really now today again ok okay yes no not any some there their they he she his her him
"""
_STOP = frozenset(_STOP_WORDS.split())


def _stem(word: str) -> str:
    """A crude stem so 'cooking' meets 'cook', 'moved' meets 'move' and 'kids' meets 'kid'."""
    word = word.lower().removesuffix("'s").removesuffix("s'")
    for suffix in ("ing", "ed", "es", "s"):
        if len(word) >= len(suffix) + 3 and word.endswith(suffix) and not word.endswith("ss"):
            word = word[: -len(suffix)]
            break
    return word[:-1] if len(word) > 3 and word.endswith("e") else word


def content_words(text: str) -> set[str]:
    """The words that carry meaning, stemmed."""
    return {_stem(w) for w in re.findall(r"[a-z][a-z']*", text.lower()) if w not in _STOP and len(w) > 1}


def to_second_person(sentence: str) -> str:
    """The person's own words said back to them: 'My husband Paul cooks.' → 'Your husband Paul cooks.'"""
    def swap(match: re.Match[str]) -> str:
        word = match.group(0)
        said = _YOU.get(word.lower(), word)
        return said[:1].upper() + said[1:] if word[:1].isupper() and word.lower() not in _I_FORMS else said

    turned = re.sub(r"\b(I|we) was\b", r"\1 were", sentence.strip(), flags=re.I)
    turned = re.sub(r"\b[A-Za-z]+(?:'[a-z]+)?\b", swap, turned)
    return turned[:1].upper() + turned[1:]


def is_ask_back(asked: str) -> bool:
    """True for a short question that asks for a fact, not for the model's thoughts."""
    words = asked.split()
    if not words or len(words) > MAX_QUESTION_WORDS or _ADVICE.search(asked):
        return False
    return "?" in asked or bool(_ASKS.search(asked))


def wanted_keys(asked: str) -> list[str]:
    """The fact keys (or key prefixes to complete) a question asks for, most specific first."""
    keys: list[str] = []
    for key, question in QUESTIONS:
        match = question.search(asked)
        if not match:
            continue
        word = next((g for g in match.groups() if g), "") if match.groups() else ""
        keys.append(key + kind_word(word) if word else key)
    for key in list(keys):
        keys += [k for k in FALLBACK_KEYS.get(key.split(":")[0] + (":" if ":" in key else ""), ()) if k not in keys]
    return keys


def find_fact(facts: dict[str, str], keys: list[str]) -> tuple[str, str] | None:
    """The first kept fact one of the keys names ('pet:' alone: any pet), or None."""
    for key in keys:
        if key in facts:
            return key, facts[key]
        if key.endswith(":"):
            for kept, phrase in reversed(facts.items()):
                if kept.startswith(key):
                    return kept, phrase
    return None


_CATEGORY_OF: dict[str, set[str]] = {}
for _category, _members in CATEGORIES.items():
    for _member in _members:
        _CATEGORY_OF.setdefault(_stem(_member.split()[-1]), set()).add(_category)
NAME_CUE = re.compile(r"\b(?:name|names|called|named|who)\b")
"""A question about a relative or pet that asks for the name; other questions about them want what was said."""


def statement_words(statement: str) -> set[str]:
    """A statement's content words and the categories they belong to ('parrot' brings 'bird', 'pet', 'animal')."""
    words = content_words(statement)
    return words | {c for w in words for c in _CATEGORY_OF.get(w, ())}


def question_words(asked: str) -> set[str]:
    """A question's content words, with other words for a category made the category's ('color' → 'colour')."""
    return {_stem(SAME_CATEGORY.get(w, w)) for w in content_words(asked)}


def find_statement(statements: list[str], asked: str) -> str:
    """The person's earlier statement sharing most content words (or categories) with the question ('' when none)."""
    wanted = question_words(asked)
    if not wanted:
        return ""
    scored = [(len(wanted & statement_words(s)), i, s) for i, s in enumerate(statements)]
    best = max(scored, default=(0, 0, ""))
    about_them = re.search(r"\b(?:i|my|we|our)\b", asked)
    needed = 1 if _RECALL_CUE.search(asked) or about_them or len(wanted) == 1 else 2
    return best[2] if best[0] >= min(needed, len(wanted)) else ""
