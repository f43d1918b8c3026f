"""Hold a reply to the profile's word budget: speak whole sentences up to it, keep the rest for later.

The paper asks the model to keep to about 30 words and to "share it over
multiple responses". Models overrun anyway; the brain speaks sentences while
they fit (the first one always, so the robot never goes silent), holds the rest,
and ends the spoken part with an offer to go on. If the person's next words ask
for more ("yes", "go on", "tell me more"), the held text is the next reply, with
no model call; anything else means they moved on and the held text is dropped.
"""

from __future__ import annotations

import re

from botson.brain.repeats import heard_sentences, said_keys, sentence_key

BUDGET_SLACK = 1.2
"""'About 30 words': a sentence that ends within 20% over the budget is still spoken."""
OFFER_MORE = "Shall I go on?"
"""Said after the spoken part when text is held, so the person knows there is more."""
OFFERS_MORE = (OFFER_MORE, "Shall I tell you more?", "Would you like to hear more?", "Shall I carry on?")
"""The offer in words the recent replies did not say (the first one unless it was said)."""
_CUES = {"yes", "yeah", "yep", "yes please", "sure", "ok", "okay", "go on", "go ahead", "continue",
         "please continue", "keep going", "tell me more", "more", "and", "and then", "what else",
         "then what", "uh huh", "mhm", "please", "please do", "do go on", "yes go on", "sure go on"}


def word_count(text: str) -> int:
    """Words as the voice will say them."""
    return len(text.split())


class WordBudget:
    """Decides, sentence by sentence, what is spoken now and what is held for the next turn."""

    def __init__(self, budget_words: int, slack: float = BUDGET_SLACK, said_before: frozenset[str] = frozenset()) -> None:
        self.budget_words = budget_words
        self.slack = slack
        """1.0: never more than budget_words (a first sentence over it is cut); more: 'about' the budget."""
        self.said_before = said_before
        """Sentence keys (repeats.sentence_key) said in the recent replies: not said again."""
        self.spoken: list[str] = []
        self.held: list[str] = []
        self.repeats = 0
        """Sentences dropped because this reply or a recent one had already said them."""
        self.repeated_clauses = 0
        """Clauses dropped because their sentence had already said them."""
        self._keys: set[str] = set()
        """The keys of the sentences this reply spoke or held."""
        self.open_clause = ""
        """A first clause handed to the voice whose sentence has not ended yet: the rest of it is said whole."""
        self.waiting_clause = ""
        """A first clause said before (2+ words), kept back to be judged with the rest of its sentence."""
        self.first_clause = ""
        """The first clause the voice was handed early ('' when the reply began with a whole sentence)."""

    def take(self, sentence: str, force: bool = False, clause: bool = False) -> str | None:
        """The text to speak now for this piece of the reply, or None when it is held (or all said before).

        The piece is judged sentence by sentence as the person hears them
        (repeats.py): a sentence this reply or a recent one already said is
        dropped, and so is a clause its own sentence already said. A first
        sentence far over the budget (a model stuck in a loop) is cut at the
        last comma within the budget, or at the budget itself; the rest is held.
        `force` says a sentence of an earlier reply again (when nothing else is left to say).
        `clause`: the piece is a first clause whose sentence goes on (see _take_clause).
        """
        if clause:
            return self._take_clause(sentence)
        if self.waiting_clause:
            sentence, self.waiting_clause = f"{self.waiting_clause} {sentence}", ""
        if self.open_clause:
            return self._rest_of_clause(sentence)
        sentence = self._fresh_part(sentence, force)
        if not sentence:
            return None
        spoken_words = sum(word_count(s) for s in self.spoken)
        limit = self.budget_words * self.slack
        if self.held or (self.spoken and spoken_words + word_count(sentence) > limit):
            self.held.append(sentence)
            return None
        if not self.spoken and word_count(sentence) > (limit if self.slack <= 1.0 else 2 * limit):
            head, tail = _cut(sentence, self.budget_words)
            self.spoken.append(head)
            self.held.append(tail)
            return head
        self.spoken.append(sentence)
        return sentence

    def _take_clause(self, clause: str) -> str | None:
        """A first clause goes to the voice at once unless it was said before: then it waits for its sentence.

        Once said, it commits its sentence: a listener hears half a sentence as a fault and a repeated
        one only as a repeat, so the rest is said whatever the repeat check would do (`_rest_of_clause`)."""
        key = sentence_key(clause)
        if (len(key.split()) >= 2 and key in (self._keys | self.said_before)) or self.held or self.spoken:
            self.waiting_clause = clause
            return None
        self._keys |= said_keys(clause) if len(key.split()) >= 2 else set()
        self.spoken.append(clause)
        self.open_clause = self.first_clause = clause
        return clause

    def _rest_of_clause(self, piece: str) -> str | None:
        """The piece's first sentence ends the spoken clause's: said whole (cut at the budget, the rest held)."""
        heard = heard_sentences(piece)
        if not heard:
            return None
        rest, others = heard[0], " ".join(heard[1:])
        whole = f"{self.open_clause} {rest}"
        unlooped, looped = without_repeated_clauses(whole)
        if looped and sentence_key(unlooped) == sentence_key(self.open_clause):
            rest = ""  # "I'm sorry, I'm sorry.": the rest only loops the clause, which stands as said
        self.repeated_clauses += looped if not rest else 0
        self.open_clause = ""
        self._keys |= {sentence_key(rest)} | said_keys(whole) if rest else set()
        limit = self.budget_words * self.slack
        if rest and word_count(whole) > (limit if self.slack <= 1.0 else 2 * limit):
            rest, tail = _cut(rest, max(self.budget_words - word_count(whole) + word_count(rest), 1))
            self.held.append(tail)
        self.spoken += [rest] if rest else []
        more = self.take(others) if others else None
        return " ".join(p for p in (rest, more) if p) or None

    def close_clause(self, closing: str) -> str:
        """The spoken clause's sentence will not come (the reply was cut): a short sentence closes it."""
        self.open_clause = ""
        self.spoken.append(closing)
        return closing

    def _fresh_part(self, piece: str, force: bool) -> str:
        """The piece's sentences that neither this reply nor (unless forced) a recent one said, loops unlooped."""
        kept: list[str] = []
        for sentence in heard_sentences(piece):
            unlooped, looped = without_repeated_clauses(sentence)
            keys = {sentence_key(sentence), sentence_key(unlooped)}
            if keys & self._keys or (keys & self.said_before and not force):
                self.repeats += 1  # small models loop: say a sentence once
                continue
            self._keys |= keys | said_keys(unlooped)
            self.repeated_clauses += looped
            kept.append(unlooped)
        return " ".join(kept)

    def offer(self) -> str:
        """The offer to go on, in words the recent replies did not say."""
        return next((o for o in OFFERS_MORE if sentence_key(o) not in self.said_before), OFFER_MORE)

    @property
    def held_text(self) -> str:
        """The sentences kept for the next turn, as one text."""
        return " ".join(self.held)


def asks_for_more(text: str) -> bool:
    """True when the person's words ask the robot to go on ('yes', 'go on', 'tell me more please')."""
    words = re.sub(r"[^a-z ]", " ", text.lower()).split()
    while words and words[-1] in ("please", "botson", "then"):
        words.pop()
    phrase = " ".join(words)
    return phrase in _CUES or (phrase.startswith(("yes ", "sure ", "okay ", "ok ")) and len(words) <= 3)


def without_repeated_clauses(sentence: str) -> tuple[str, int]:
    """The sentence with clauses it already said dropped, and how many ("I'm sorry, no, I'm sorry, no." → once).

    Small models loop inside a sentence too. A repeated clause of 2+ words starts
    a dropped run (one-word repeats then go with it), so "No, no, that's fine"
    and the like are left alone.
    """
    unlooped = _without_stutter(sentence)
    clauses = _clauses(unlooped.strip())
    kept: list[str] = []
    seen: set[str] = set()
    dropping = False
    for clause in clauses:
        key = sentence_key(clause)
        cut_short = dropping and any(seen_key.startswith(key) for seen_key in seen)  # the loop cut mid-clause
        dropping = cut_short or (key in seen and (dropping or len(key.split()) >= 2))
        if dropping:
            continue
        seen.add(key)
        kept.append(clause)
    if len(kept) == len(clauses):
        return unlooped, 0
    text = " ".join(kept).rstrip(",; ")
    ending = re.search(r"[.!?…]+$", sentence.strip())
    ending_text = ending.group(0) if ending else "."
    return text + ("" if text.endswith(ending_text) else ending_text), len(clauses) - len(kept)


ABBREVIATIONS = frozenset({"mr", "mrs", "ms", "dr", "st", "prof", "mt", "vs", "etc", "e.g", "i.e", "no", "jr", "sr"})
"""Words whose full stop does not end a clause."""


def _clauses(text: str) -> list[str]:
    """The text split after each , ; . ! or ? (not after "Dr." and the like)."""
    clauses: list[str] = []
    for piece in re.split(r"(?<=[,;.!?])\s+", text):
        last_word = clauses[-1].split()[-1].lower().rstrip(".") if clauses and clauses[-1].endswith(".") else ""
        if last_word in ABBREVIATIONS:
            clauses[-1] += " " + piece
        else:
            clauses.append(piece)
    return clauses


STUTTER = re.compile(r"\b(\w+)(?:[- ]\1\b){3,}", re.IGNORECASE)
"""A word said 4+ times in a row ("happy-happy-happy-happy…"): a small model's token loop."""


def _without_stutter(text: str) -> str:
    """A word looped 4+ times in a row, said once."""
    return STUTTER.sub(r"\1", text)


def _cut(sentence: str, budget_words: int) -> tuple[str, str]:
    """Split a run-on sentence at the last comma within the budget (else at the budget)."""
    words = sentence.split()
    head = words[:budget_words]
    commas = [i for i, w in enumerate(head) if w.endswith((",", ";", ":")) and i >= budget_words // 3]
    end = commas[-1] + 1 if commas else budget_words
    spoken = " ".join(words[:end]).rstrip(",;:") + "."
    return spoken, " ".join(words[end:])
