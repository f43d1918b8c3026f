"""The brain: one inference gives the spoken reply and the sentiment that picks the gesture (paper, III-A/B).

brain.py      Brain: history, streaming events, word budget, fallback chain, apology
factory.py    make_brain(config, profile): the backend chain from [brain]
embedded.py   in-process llama.cpp (SmolLM2-135M), the offline default
remote.py     OpenAI, Azure OpenAI and OpenAI-compatible servers through the openai SDK
scripted.py   a backend that replies from a script (tests, demos)
stream.py     reading a JSON reply while it streams
parse.py      turning any raw reply into a speakable text and a valid sentiment
budget.py     word budget and held text; history.py the context window; prompt.py example turns
evaluate.py   `botson eval brain`
"""
