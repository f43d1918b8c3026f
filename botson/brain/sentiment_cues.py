"""Which sentiments the person's words leave open: the grammar then lets a small model choose only among those.

SmolLM2-135M picks "happy" for most greetings and "sad" for plain news
(measured with `botson eval brain`, docs/brain.md). With the profile's
`sentiment_cues = true`, each reply's schema lists only the sentiments the
words support: a turn that opens with a greeting (or says goodbye) is a
greeting (or a greeting with sad news); "sad" needs a word of loss, worry or
pain; a word of dancing makes it a dance; otherwise "happy" and "serious" stay
open. Words are matched whole, in any case; when nothing
is left, every sentiment is open again.
"""

from __future__ import annotations

import re

from botson.profile import Profile

GREETING_START = re.compile(
    r"^\W*(?:(?:oh|well|and|ok|okay),?\s+)?(?:hi|hello|hey|hiya|howdy|heya|greetings|yo|good (?:morning|afternoon|"
    r"evening|night|day)|morning|evening|afternoon|bye|goodbye|good ?bye|see you|farewell|nice to meet you|"
    r"pleased to meet you|welcome|thanks,? (?:bye|goodbye|see you))\b", re.I)
FAREWELL = re.compile(r"\b(?:bye|goodbye|see you|see ya|good night|farewell|i have to go|i've got to go|got to go|"
                      r"gotta go|talk (?:to you )?(?:later|soon|tomorrow)|until next time|take care)\b", re.I)
SAD = re.compile(
    r"\b(?:sad|sadly|sick|ill|hurt|hurts|pain|painful|injured|died|dead|death|dying|passed away|lost|lose|"
    r"losing|failed|fail|failing|broke|broken|worried|worry|worrying|scared|afraid|frightened|lonely|alone|miss|"
    r"missing|cry|cried|crying|tears|tired|exhausted|awful|terrible|horrible|bad|worst|upset|angry|mad|hospital|"
    r"funeral|divorce|fired|stress|stressed|unhappy|depressed|bored|boring|hate|cancelled|canceled|rejected|"
    r"accident|stolen|robbed|unwell|fever|flu|cold|headache|crash|crashed|disappointed|nervous|anxious|"
    r"hard day|rough|struggling|can't sleep|no one|nobody)\b", re.I)
DANCE = re.compile(r"\b(?:dance|dances|dancing|danced|boogie|moves|groove|grooving|party|disco|shake it|twirl|"
                   r"spin around|bust a move|dance-off|conga|waltz|salsa|tango|ballet|hip hop)\b", re.I)
ALWAYS_OPEN = ("happy", "serious")


def open_sentiments(text: str, profile: Profile) -> list[str]:
    """The profile's sentiments these words leave open, in the profile's order (all when none fits)."""
    names = profile.sentiment_names
    greets = bool(GREETING_START.search(text) or FAREWELL.search(text))
    sad, dance = bool(SAD.search(text)), bool(DANCE.search(text))
    if greets:
        wanted = {"greeting", *({"sad"} if sad else ())}
    elif dance and not sad:
        wanted = {"dance"}
    else:
        wanted = {*ALWAYS_OPEN, *({"sad"} if sad else ())}
    kept = [n for n in names if n in wanted or n not in ("greeting", "sad", "dance", *ALWAYS_OPEN)]
    return kept or names
