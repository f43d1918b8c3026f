"""What kind of thing a word names ('parrot' is a bird, 'coffee' a drink): the little world knowledge recall needs.

A person asks "Which bird did I tell you about?" after "Our parrot Mango can
say hello": the question and the statement share no word, only a category.
Each category lists common members; a statement's words bring their
categories with them when memory looks for the one a question asks about.
"""

from __future__ import annotations

from botson.brain.memory_rules import PETS

CATEGORIES: dict[str, tuple[str, ...]] = {
    "bird": ("parrot", "budgie", "canary", "chicken", "hen", "duck", "owl", "pigeon", "cockatoo", "parakeet"),
    "pet": PETS,
    "animal": (*PETS, "cow", "sheep", "pig", "goat", "lion", "tiger", "elephant", "monkey", "bear", "mouse"),
    "drink": ("coffee", "tea", "water", "juice", "milk", "beer", "wine", "lemonade", "cola", "soda", "smoothie",
              "cocoa", "espresso", "latte", "cappuccino"),
    "food": ("pizza", "pasta", "rice", "bread", "cake", "chocolate", "sushi", "curry", "burger", "salad", "soup",
             "noodle", "chip", "fries", "cheese", "ice cream", "steak", "taco", "sandwich", "fruit", "apple",
             "banana", "egg", "pancake", "biscuit", "cookie", "dumpling", "kebab", "lasagne", "lasagna"),
    "instrument": ("guitar", "piano", "violin", "drum", "flute", "cello", "trumpet", "saxophone", "ukulele",
                   "harp", "clarinet", "bass", "keyboard", "harmonica", "accordion", "trombone", "banjo"),
    "sport": ("football", "soccer", "tennis", "basketball", "cricket", "rugby", "golf", "swimming", "running",
              "cycling", "hockey", "baseball", "volleyball", "badminton", "skiing", "climbing", "boxing", "yoga",
              "netball", "karate", "judo", "surfing", "skating"),
    "game": ("chess", "card", "poker", "scrabble", "sudoku", "crossword", "monopoly", "minecraft", "draughts",
             "checkers", "bridge", "video game", "board game", "puzzle", "domino", "bingo"),
    "colour": ("red", "blue", "green", "yellow", "orange", "purple", "pink", "black", "white", "brown", "grey",
               "gray", "gold", "silver", "turquoise", "violet"),
    "subject": ("maths", "math", "biology", "chemistry", "physics", "history", "geography", "english", "art",
                "music", "french", "spanish", "german", "science", "literature", "economics", "law", "medicine",
                "computing", "philosophy", "psychology", "engineering"),
    "hobby": ("hiking", "painting", "reading", "gardening", "knitting", "cooking", "baking", "fishing",
              "photography", "drawing", "singing", "dancing", "writing", "sewing", "walking", "camping"),
    "job": ("teacher", "nurse", "doctor", "pilot", "engineer", "baker", "vet", "farmer", "chef", "cook", "driver",
            "lawyer", "dentist", "builder", "plumber", "electrician", "scientist", "student", "artist", "writer",
            "police", "firefighter", "cleaner", "waiter", "waitress", "programmer", "developer", "accountant",
            "shop", "mechanic", "carpenter", "nanny", "librarian", "pharmacist", "surgeon", "soldier"),
}
"""Category word → common members (singular; matched by stem)."""
SAME_CATEGORY = {"color": "colour", "work": "job", "profession": "job", "occupation": "job", "living": "job",
                 "beverage": "drink", "meal": "food", "dish": "food", "pastime": "hobby"}
"""Other words a question uses for a category."""

