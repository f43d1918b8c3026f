"""Rules that find the facts a person states about themselves, in the many ways people say them.

Each rule gives a key (a later fact of the same key replaces the earlier one)
and a phrase about `{who}` (the person, by name once it is known). The rules
are built from kinds of statement, not from example sentences: a name ("I'm
Rosa", "the name's Rosa", "Rosa here", "I go by Rosa"), work ("I'm a pilot",
"I work at the bakery"), family and pets by name ("my husband Paul", "a puppy
called Pepper", "two kids, Max and Emma"), places ("visiting from Canada", "I
grew up in Lima"), likes ("my favourite food is pizza", "I'm into chess"), age,
studies and games.
"""

from __future__ import annotations

import re

_NAME = r"([A-Z][a-zA-Z'-]{1,20})"
"""A name as speech-to-text writes it: capitalised."""
_ANY_NAME = r"([A-Za-z][a-zA-Z'-]{1,20})"
"""A name after an unmistakable cue ('my name is sam'), in any case."""
NOT_NAMES = frozenset({
    "sorry", "fine", "good", "great", "okay", "ok", "here", "back", "not", "so", "very", "just", "also",
    "really", "actually", "a", "an", "the", "from", "in", "at", "going", "feeling", "happy", "sad", "tired",
    "hungry", "glad", "busy", "new", "botson", "robot", "well", "done", "ready", "afraid", "sure", "learning",
    "still", "bored", "excited", "home", "late", "sick", "ill", "cold", "hot", "lost", "confused", "worried",
    "it", "that", "this", "there", "what", "who", "hello", "hi", "hey", "thanks", "thank", "me", "you",
    "trying", "looking", "having", "doing", "getting", "off", "on", "into", "about", "like", "all", "too",
    "married", "retired", "single", "alone", "scared", "nervous", "angry", "upset", "interested", "curious",
    "working", "studying", "visiting", "living", "staying", "pretty", "quite", "kind", "bit", "no", "yes",
    "dutch", "french", "greek", "thai", "swiss", "welsh", "american", "canadian", "australian", "italian",
    "indian", "german", "mexican", "brazilian", "korean", "russian", "nigerian", "kenyan", "european",
    "african", "asian", "christian", "muslim", "jewish", "vegan", "vegetarian", "monday", "tuesday",
    "wednesday", "thursday", "friday", "saturday", "sunday"})
"""Words that follow "I'm" without being a name (feelings, states, nationalities, days)."""
_NOT_NAME_ENDINGS = ("ese", "ish")
"""'I'm Japanese', 'I'm Spanish': nationalities, not names."""
RELATIVES = ("daughter", "son", "wife", "husband", "partner", "brother", "sister", "mother", "father", "mom",
             "mum", "dad", "grandmother", "grandfather", "grandma", "grandpa", "granddaughter", "grandson",
             "friend", "best friend", "boyfriend", "girlfriend", "fiance", "fiancee", "baby", "uncle", "aunt",
             "cousin", "nephew", "niece", "neighbour", "neighbor", "boss", "teacher", "flatmate", "roommate")
RELATIVE_GROUPS = ("kids", "children", "sons", "daughters", "brothers", "sisters", "grandchildren",
                   "grandkids", "twins", "parents", "friends", "cousins")
PETS = ("dog", "cat", "puppy", "kitten", "rabbit", "bunny", "hamster", "guinea pig", "parrot", "budgie",
        "fish", "goldfish", "horse", "pony", "bird", "turtle", "tortoise", "lizard", "snake", "pet")
_PET = f"(?i:{'|'.join(PETS)})"
_RELATIVE = f"(?i:{'|'.join(RELATIVES)})"
_GROUP = f"(?i:{'|'.join(RELATIVE_GROUPS)})"
_CALLED = r"(?i:'s name is\s+|,?\s+(?:(?:is |who is |whose name is )?(?:called|named)\s+|is\s+|whose name is\s+)?)"
_REST = r"([^.,!?;]{2,40}?)(?=\s+(?:and|but|because|so)\s|[.,!?;]|$)"
"""A short phrase, up to punctuation or a joining word."""
_PLACE = r"((?:[A-Z][\w'-]+)(?:\s+[A-Z][\w'-]+){0,2})"
"""A place as speech-to-text writes it: one to three capitalised words."""
_NUMBER_WORDS = ("one|two|three|four|five|six|seven|eight|nine|ten|eleven|twelve|thirteen|fourteen|fifteen|"
                 "sixteen|seventeen|eighteen|nineteen|twenty|thirty|forty|fifty|sixty|seventy|eighty|ninety")
_AGE = rf"(\d{{1,3}}|(?:{_NUMBER_WORDS})(?:[- ](?:one|two|three|four|five|six|seven|eight|nine))?)"
_COUNT = r"(?:(?:two|three|four|five|2|3|4|5)\s+)?"
_WHEN = r"(?:every|on|at|in|with|a lot|sometimes|often|daily|weekly|most|all|each|when|for|there|here|too)\b"
"""Words that start when or where ('I play every weekend'), not what."""
_NOT_JOB_START = frozenset({"bit", "little", "lot", "fan", "big", "huge", "real", "kind", "sort", "fast", "quick",
                            "good", "bad", "great", "terrible", "slow", "long", "very"})
"""'I'm a bit tired' is no job."""

Rule = tuple[str, re.Pattern[str], str]
RULES: list[Rule] = [
    ("name", re.compile(rf"(?i:\b(?:my (?:real |actual |full |first )?name(?: is|'s)|the name(?: is|'s)|call me|"
                        rf"i go by|i'm called|i am called|you can call me|everyone calls me|people call me|"
                        rf"my friends call me|they call me)\s+(?:really\s+|actually\s+|just\s+)?){_ANY_NAME}"),
     "{0}"),
    ("name", re.compile(rf"(?i:\b(?:I'm|I am)\s+(?:really\s+|actually\s+)?){_NAME}(?=$|[\s,.!?])"), "{0}"),
    ("name", re.compile(rf"(?i:\b(?:it's|it is|this is)\s+){_NAME}(?i:\s+(?:here|speaking))\b"), "{0}"),
    ("name", re.compile(rf"(?:^|[,.!?]\s*|\b(?i:hi|hello|hey|evening|morning|afternoon),?\s+)(?!I\b){_NAME}"
                        rf"(?i:\s+(?:here|speaking))\b"), "{0}"),
    ("pet", re.compile(rf"(?i:\b(?:an?|my|our)\s+(?:little\s+|new\s+|old\s+|pet\s+)?)({_PET}){_CALLED}{_NAME}"),
     "{who}'s {0} is called {1}"),
    ("pet", re.compile(rf"\b{_NAME}(?i:\s+is\s+(?:my|our)\s+(?:little\s+|new\s+|old\s+|pet\s+)?)({_PET})\b"),
     "{who}'s {1} is called {0}"),
    ("family", re.compile(rf"(?i:\b(?:my|our)\s+(?:little\s+|older\s+|younger\s+|big\s+|eldest\s+|youngest\s+)?)"
                          rf"({_RELATIVE}){_CALLED}{_NAME}"), "{who}'s {0} is called {1}"),
    ("family", re.compile(rf"\b{_NAME}(?i:\s+is\s+my\s+(?:little\s+|older\s+|younger\s+|big\s+|best\s+)?)"
                          rf"({_RELATIVE})\b"), "{who}'s {1} is called {0}"),
    ("family", re.compile(rf"(?i:\b(?:I've got|I have|I got|we have|we've got|my)\s+)({_COUNT}{_GROUP})"
                          rf"(?i:,?\s+(?:called\s+|named\s+|are\s+|:\s*)?){_NAME}(?i:,?\s+(?:and|&)\s+){_NAME}"),
     "{who} has {0}, {1} and {2}"),
    ("job", re.compile(rf"\b(?:I work as|my job is|I'm working as|I am working as|I'm employed as)\s+{_REST}",
                       re.I), "{who} works as {0}"),
    ("job", re.compile(r"(?i:\bI(?:'m| am)\s+)(?i:(an?|the)\s+)(?!(?i:" + "|".join(_NOT_JOB_START) + r")\b)"
                       rf"{_REST}"), "{who} is {0} {1}"),
    ("job", re.compile(r"\bI ([a-z]+) ([^.,!?;]{2,30}?) (?:for a living|for work|as a job)\b", re.I),
     "{who} {0} {1} for a living"),
    ("workplace", re.compile(rf"\bI work (?:at|in|for)\s+{_REST}", re.I), "{who} works at {0}"),
    ("from", re.compile(rf"(?i:\b(?:I'm|I am|I come|I came|originally|visiting|over|here|I'm visiting|"
                        rf"I am visiting)\s+(?:all the way\s+|originally\s+)?from\s+(?:the\s+)?){_PLACE}"),
     "{who} is from {0}"),
    ("from", re.compile(rf"(?i:\b(?:I grew up|I was born|I was raised)\s+in\s+){_PLACE}"), "{who} is from {0}"),
    ("lives", re.compile(rf"(?i:\b(?:I live|I'm living|I am living|I live near|we live|I moved|I just moved)\s+"
                         rf"(?:in|to|near|at)\s+(?:the\s+)?){_PLACE}"), "{who} lives in {0}"),
    ("age", re.compile(rf"(?i:\bI(?:'m| am| just turned| turned| will be| am now)\s+){_AGE}(?i:\s+years?\s+old|"
                       r"\s+today|\s+now|(?=[.,!?]|$))", re.I), "{who} is {0} years old"),
    ("studies", re.compile(rf"\bI(?:'m| am)? stud(?:y|ying)\s+{_REST}", re.I), "{who} studies {0}"),
    ("studies", re.compile(rf"\bI(?:'m| am) learning\s+{_REST}", re.I), "{who} is learning {0}"),
    ("plays", re.compile(rf"\bI (?:play|like to play|love to play|love playing|like playing)\s+(?!{_WHEN}){_REST}",
                         re.I), "{who} plays {0}"),
    ("teaches", re.compile(rf"\bI(?:'m| am)? teach(?:ing)?\s+(?!{_WHEN}){_REST}", re.I), "{who} teaches {0}"),
    ("favourite", re.compile(rf"(?i:\bmy\s+favou?rite\s+)([a-z]+(?:\s[a-z]+)?)(?i:\s+is\s+|'s\s+){_REST}"),
     "{who}'s favourite {0} is {1}"),
    ("favourite", re.compile(r"\b([A-Za-z]+(?:\s[a-z]+)?)(?i:\s+(?:is|are)\s+my\s+favou?rite\s+)([a-z]+)\b"),
     "{who}'s favourite {1} is {0}"),
    ("likes", re.compile(rf"\bI (?:really |just |absolutely )?(?:love|like|enjoy|adore)\s+(?!to\b|you\b|it\b|that\b)"
                         rf"{_REST}", re.I), "{who} likes {0}"),
    ("likes", re.compile(rf"\bI(?:'m| am) (?:really |very |a big |a huge |such a )?(?:into|fan of|a fan of)\s+{_REST}",
                         re.I), "{who} likes {0}"),
    ("doing", re.compile(r"\b(?:I want to|I'd like to|let's|we are going to|we're going to) (?:do|play|try)\s+"
                         r"([^.,!?;]{2,40}?)\s+(?:with you|together)", re.I), "today {who} wants to do {0} with you"),
]
"""(kind, pattern, phrase): the person's words that state a fact, and the note it becomes."""
KEYED_KINDS = ("pet", "family", "favourite")
"""Kinds whose first group is part of the key (one dog and one cat, each with its name)."""
SAME_KIND = {"children": "kids", "child": "kids", "kid": "kids", "grandkids": "grandchildren",
             "mom": "mother", "mum": "mother", "dad": "father", "puppy": "dog", "kitten": "cat",
             "bunny": "rabbit", "neighbor": "neighbour", "roommate": "flatmate"}
"""Words that name the same kind of pet or relative: one key for both."""


def kind_word(words: str) -> str:
    """The key word for a pet, relative or favourite ('two kids' → 'kids', 'Puppy' → 'dog')."""
    word = words.lower().split()[-1] if words.split() else ""
    return SAME_KIND.get(word, word)


def _about(phrase: str) -> int:
    """Which group names the pet, relative or favourite: the one after "{who}'s" (0 or 1)."""
    return 1 if "{who}'s {1}" in phrase or "favourite {1}" in phrase else 0


def _key(kind: str, groups: list[str], phrase: str) -> str:
    """The fact's key: the kind, with the pet, relative or favourite it is about."""
    return f"{kind}:{kind_word(groups[_about(phrase)])}" if kind in KEYED_KINDS else kind


def _value(kind: str, index: int, group: str, phrase: str) -> str:
    """A group as it goes into the phrase: kind words in lower case, the rest as said."""
    return group.lower() if kind in KEYED_KINDS and index == _about(phrase) else group


def third_person(verb: str) -> str:
    """'bake' → 'bakes', 'teach' → 'teaches', 'fly' → 'flies' (a fact is said about {who})."""
    if verb.endswith(("ch", "sh", "s", "x", "z", "o")):
        return verb + "es"
    if verb.endswith("y") and verb[-2:-1] not in "aeiou":
        return verb[:-1] + "ies"
    return verb + "s"


def facts_in(text: str) -> list[tuple[str, str]]:
    """(key, phrase) for each fact the rules find in one utterance, in order (questions state nothing)."""
    found: list[tuple[str, str]] = []
    statements = " ".join(s for s in re.split(r"(?<=[.!?])\s+", text) if not s.rstrip().endswith("?"))
    for kind, pattern, phrase in RULES:
        for match in pattern.finditer(statements):
            groups = [g.strip() for g in match.groups()]
            if kind == "name":
                if groups[-1].lower() in NOT_NAMES or groups[-1].lower().endswith(_NOT_NAME_ENDINGS):
                    continue
                groups[-1] = groups[-1][:1].upper() + groups[-1][1:]
            values = [_value(kind, i, g, phrase) for i, g in enumerate(groups)]
            if phrase.startswith("{who} {0}"):
                values[0] = third_person(values[0].lower())
            key = _key(kind, values, phrase)
            if key in dict(found):
                continue  # the first, more specific rule of a kind wins within one utterance
            found.append((key, phrase.format(*values, who="{who}")))
    return found


def statements_in(text: str) -> list[str]:
    """The person's statements of three words or more ('My husband Paul is cooking tonight.'), questions left out."""
    sentences = re.split(r"(?<=[.!?])\s+", text.strip())
    return [s.strip() for s in sentences if s.strip() and not s.strip().endswith("?") and len(s.split()) >= 3]
