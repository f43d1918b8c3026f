"""Reading a transcript: the last words that promise more, and which words are Whisper repeating itself.

One list of open endings serves every reader of a pause transcript (the
end-of-turn decision's words verdict and the words-only adaptive end).

Whisper decoding a short window sometimes runs past the end of the speech by
starting the transcript again and breaking off ('Do you remember me? Do you
remember'). Those words were never said; judged as the person's, their last
word ('remember', 'my') reads as an unfinished thought and holds the turn open.
"""

from __future__ import annotations

import re

OPEN_ENDINGS = frozenset({
    "and", "but", "or", "nor", "so", "because", "cause", "if", "unless", "than", "while", "whereas", "although",
    "the", "a", "an", "my", "your", "our", "their", "to", "of", "with", "for", "from", "in", "on", "at", "by",
    "about", "into", "onto", "is", "are", "was", "were", "that", "um", "uh", "uhm", "umm", "erm", "er", "ah", "hmm", "mm",
})
"""Last words that promise more (conjunctions, prepositions, articles, copulas, fillers)."""
MIN_FINISHED_WORDS = 2
"""A shorter transcript is too little to call a finished turn, unless it is a short answer."""
SHORT_ANSWERS = frozenset({
    "yes", "yeah", "yep", "no", "nope", "okay", "ok", "sure", "thanks", "bye", "goodbye", "maybe", "fine",
})
"""One word that answers and ends a turn ('Yes.', 'Okay'), with or without Whisper's full stop. Not greetings
('Hello' usually leads into more) nor 'What?' (Whisper writes it at a pause before the rest of a question)."""
MIN_LOOP_WORDS = 2
"""A repeated tail this long or longer is a loop; one word ('What time is it? What') may be the person going on."""
_WORD = re.compile(r"[a-z0-9']+", re.IGNORECASE)
_SENTENCE_END = re.compile(r"[.?!]")


def repeats_a_sentence(text: str) -> bool:
    """True when a sentence of 2+ words comes twice in a row (Whisper's loop on a short window)."""
    sentences = [" ".join(part.lower().split()) for part in _SENTENCE_END.split(text) if part.strip()]
    return any(a == b and " " in a for a, b in zip(sentences, sentences[1:], strict=False))


def without_looped_tail(text: str) -> str:
    """The text without a broken-off tail that restarts an earlier sentence (a loop, not the person's words).

    'Do you remember me? Do you remember' -> 'Do you remember me?'. A text that ends with
    a whole sentence is left alone (a whole repeated sentence is repeats_a_sentence's case)."""
    stripped = text.rstrip()
    if stripped.endswith((".", "?", "!")) and not stripped.endswith(("..", "\u2026")):
        return text
    matches = list(_WORD.finditer(stripped))
    words = [m.group().lower() for m in matches]
    starts = _sentence_starts(stripped, matches)
    for tail_start in starts[1:]:  # earliest first: the longest looped tail goes
        tail = words[tail_start:]
        if len(tail) >= MIN_LOOP_WORDS and any(words[s:s + len(tail)] == tail for s in starts if s < tail_start):
            return stripped[: matches[tail_start].start()].rstrip()
    return text


def _sentence_starts(text: str, matches: list[re.Match[str]]) -> list[int]:
    """Indices of the words that open a sentence (the first word, and each after a . ? or !)."""
    return [i for i, m in enumerate(matches)
            if i == 0 or _SENTENCE_END.search(text, matches[i - 1].end(), m.start())]


WH_WORDS = frozenset({"what", "what's", "why", "how", "where", "when", "who", "which", "whose"})
AUXILIARIES = frozenset({
    "do", "does", "did", "can", "could", "will", "would", "should", "shall", "may", "might", "must",
    "is", "are", "was", "were", "am", "have", "has", "had", "isn't", "aren't", "don't", "doesn't", "didn't",
    "can't", "won't", "wouldn't", "couldn't", "shouldn't",
})
"""Words that open a yes/no question ('Can you...', 'Is it...')."""
BE_FORMS = frozenset({"is", "are", "was", "were", "am"})
SUBJECTS = frozenset({"i", "you", "we", "they", "he", "she", "it"})
MIN_WH_WORDS = 3
MIN_YES_NO_WORDS = 5
"""A question this long has its verb and what follows it ('What is your name?', 'Do you remember my name?');
a shorter yes/no question is often the held opening of a longer one ('Can you tell me? | what the weather is
like', 'Do you want them?'): the pitch decides those. Chosen on the turn set's tuning part (docs/latency.md)."""
OPENERS = frozenset({
    "hello", "hi", "hey", "hiya", "thank you", "thanks", "good morning", "good afternoon", "good evening",
    "excuse me", "sorry", "well", "so", "oh", "okay so", "ok so", "listen", "look",
})
"""A greeting, thanks or discourse marker said alone: a person who says 'Hello Botson,' or 'Thank you,'
often goes on after the comma ('..., my name is Sam.')."""
VOCATIVES = frozenset({"botson", "robot", "buddy", "friend"})
"""Names the person may add to an opener ('Hey Botson'); one other word may stand for a name Whisper misheard."""


def last_sentence_words(text: str) -> list[str]:
    """The words of the text's last sentence, lower case."""
    parts = [p for p in _SENTENCE_END.split(text.strip()) if _WORD.search(p)]
    return [w.lower() for w in _WORD.findall(parts[-1])] if parts else []


def complete_question(text: str) -> bool:
    """True for a question that reads whole: ends '?', opens with a wh-word (MIN_WH_WORDS words or more) or an
    auxiliary (MIN_YES_NO_WORDS), and does not end on 'do you' (a question without its verb) or 'please'."""
    words = last_sentence_words(text)
    if not text.rstrip().endswith("?") or not words:
        return False
    needed = MIN_WH_WORDS if words[0] in WH_WORDS else MIN_YES_NO_WORDS if words[0] in AUXILIARIES else 0
    if not needed or len(words) < needed:
        return False
    without_verb = words[-1] in SUBJECTS and words[-2] in AUXILIARIES and words[-2] not in BE_FORMS
    return not without_verb and words[-1] != "please"


def only_opener(text: str) -> bool:
    """True when the whole text is an opener, with or without a name ('Hey, Botson.', 'Thank you.')."""
    words = [w.lower() for w in _WORD.findall(text)]
    while words and words[-1] in VOCATIVES:
        words.pop()
    return bool(words) and (" ".join(words) in OPENERS or " ".join(words[:-1]) in OPENERS)


def short_answer(text: str) -> bool:
    """True for a short answer said alone, or with one more word ('No.', 'Yes, please.', 'No thanks.')."""
    words = [w.lower() for w in _WORD.findall(text)]
    return 1 <= len(words) <= 2 and words[0] in SHORT_ANSWERS
