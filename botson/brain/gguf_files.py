"""brain.model = "auto" without a server: the best chat GGUF file already on disk, run in-process by llama.cpp.

The usual folders (brain.auto_model_dirs: ~/.botson/models, ~/models, LM
Studio's and llama.cpp's caches, Hugging Face's hub) are searched for *.gguf
files; embedding and speech models are left out by name, a file that is not a
GGUF (its first four bytes) or that would not fit in the free memory is
skipped with a line saying why, and the rest are ranked by file size (the
larger model first), then instruction-tuned first. Nothing is downloaded.
"""

from __future__ import annotations

import re
from pathlib import Path

from botson.brain.discover import NOT_CHAT, Candidate

GGUF_MAGIC = b"GGUF"
MEMORY_SHARE_MAX = 0.7
"""A model file may use at most this share of the memory available now (the rest of Botson needs room)."""
MAX_FILES = 200
"""Files looked at per folder at most (a huge model cache is not walked to the end)."""
_SPLIT_PART = re.compile(r"-(\d{5})-of-\d{5}\.gguf$", re.I)
_INSTRUCT = re.compile(r"instruct|chat|-it\b|\bit\b", re.I)


def available_bytes(meminfo: Path = Path("/proc/meminfo")) -> int:
    """Memory available now, in bytes (0 when unknown: no limit)."""
    try:
        for line in meminfo.read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return 0


def gguf_files(dirs: tuple[str, ...]) -> list[Path]:
    """The chat *.gguf files under the folders (by name; first part only of a split model), each file once."""
    found: dict[Path, Path] = {}
    for folder in dirs:
        root = Path(folder).expanduser()
        if not root.is_dir():
            continue
        for count, path in enumerate(sorted(root.rglob("*.gguf"))):
            if count >= MAX_FILES:
                break
            split = _SPLIT_PART.search(path.name)
            if path.is_file() and (split is None or split.group(1) == "00001") and not NOT_CHAT.search(path.name):
                found.setdefault(path.resolve(), path)  # a file linked twice (a cache's blobs) is one model
    return list(found.values())


def problem(path: Path, memory_bytes: int) -> str:
    """'' when the file looks like a chat model that fits, else why it is skipped."""
    try:
        with path.open("rb") as handle:
            magic = handle.read(4)
        size = path.stat().st_size
    except OSError as exc:
        return f"cannot be read ({exc.strerror})"
    if magic != GGUF_MAGIC:
        return "not a GGUF file"
    if memory_bytes and size > MEMORY_SHARE_MAX * memory_bytes:
        return f"{size / 1e9:.1f} GB does not fit in the {memory_bytes / 1e9:.1f} GB of memory available"
    return ""


def find_gguf(dirs: tuple[str, ...], memory_bytes: int | None = None) -> list[Candidate]:
    """Every chat GGUF file found, best first; the first usable one is marked chosen, the rest say why not."""
    memory = available_bytes() if memory_bytes is None else memory_bytes
    files = gguf_files(dirs)
    files.sort(key=lambda p: (p.stat().st_size, bool(_INSTRUCT.search(p.name))), reverse=True)
    found: list[Candidate] = []
    chosen = False
    for path in files:
        why = "a better model was chosen" if chosen else problem(path, memory)
        found.append(Candidate("", str(path), usable=not why, why=why))
        chosen = chosen or not why
    return found
