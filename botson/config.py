"""botson.toml: one file of settings, validated so a typo names itself and the allowed values.

Each organ has a section (a frozen dataclass below); config_check.py reads a
table into one. A field's allowed values are given by a Literal type or by
CHOICES; unknown keys are refused with the list of known ones. Secrets never
live here: a section names the environment variable.
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from botson.config_check import build
from botson.errors import ConfigError

CONFIG_ENV = "BOTSON_CONFIG"
"""Environment variable that points at botson.toml."""


def data_dir() -> Path:
    """Where Botson keeps its log and generated files (BOTSON_HOME or ~/.local/share/botson)."""
    home = os.environ.get("BOTSON_HOME")
    if home:
        return Path(home).expanduser()
    return Path(os.environ.get("XDG_DATA_HOME", "~/.local/share")).expanduser() / "botson"


AUTO_SERVERS = ("http://127.0.0.1:11434/v1", "http://127.0.0.1:1234/v1", "http://127.0.0.1:8080/v1",
                "http://127.0.0.1:8000/v1")
"""Where brain.model = "auto" looks: Ollama, LM Studio, llama.cpp's server, vLLM."""
AUTO_MODEL_DIRS = ("~/.botson/models", "~/models", "~/.lmstudio/models", "~/.cache/lm-studio/models",
                   "~/.cache/llama.cpp", "~/.cache/huggingface/hub")
"""Where brain.model = "auto" looks for GGUF files when no server answers: Botson's, LM Studio's, llama.cpp's,
Hugging Face's."""


@dataclass(frozen=True)
class BrainConfig:
    """The LLM: which model answers, and what to fall back on."""

    model: str = "embedded"
    """'embedded' (in-process llama.cpp), 'auto' (the best local server's model, else embedded),
    'openai:MODEL', 'azure:DEPLOYMENT', or 'http://host/v1|MODEL'."""
    fallback: tuple[str, ...] = ("embedded",)
    """Models tried in order when the first one fails."""
    api_key_env: str = "OPENAI_API_KEY"
    """Name of the environment variable holding the API key (never the key itself)."""
    base_url: str = ""
    """Base URL of an OpenAI-compatible server (Ollama, vLLM, LM Studio, llama.cpp)."""
    azure_endpoint: str = ""
    azure_api_version: str = "2024-10-21"
    timeout_s: float = 20.0
    """Longest wait for the whole reply, seconds."""
    max_retries: int = 2
    context_tokens: int = 2048
    """Context window of the model: the history is trimmed to fit."""
    threads: int = 1
    """CPU threads for the embedded model. 1 by measurement: with other work on the CPU (STT, TTS),
    llama.cpp's threads wait on each other and 2 threads ran 10x slower than 1 on a busy 2-core host."""
    prompt_threads: int = 0
    """CPU threads for evaluating the embedded model's prompt (each turn's new words); 0: two when the
    process may use 2+ cores, else one. Its OpenMP workers sleep rather than spin (docs/latency.md)."""
    temperature: float = 0.3
    """Sampling temperature. 0.3 by measurement: SmolLM2's sentiment agreement went from about 60 %
    at 0.7 to about 73 % at 0.3 (`botson eval brain`, several runs each)."""
    seed: int = -1
    """Sampling seed for the embedded model (-1: random each turn)."""
    repeat_penalty: float = 1.0
    """llama.cpp's penalty on tokens the embedded model said in its last 64 (1.0: none)."""
    azure_api_key_env: str = "AZURE_OPENAI_API_KEY"
    """Name of the environment variable holding the Azure OpenAI key (never the key itself)."""
    connect_timeout_s: float = 5.0
    """Longest wait to connect to a remote model, seconds."""
    stall_timeout_s: float = 10.0
    """Longest silence from a remote model before its reply counts as stalled, seconds."""
    remote_context_tokens: int = 16384
    """Context window assumed for remote models (context_tokens is the embedded model's)."""
    reasoning_effort: Literal["", "none", "minimal", "low", "medium", "high"] = ""
    """Reasoning models (GPT-5 family, o-series) only; empty: the lowest the model accepts, for speed."""
    realtime_turn_detection: Literal["botson", "server_vad", "semantic_vad"] = "botson"
    """Realtime models: who ends the person's turn (Botson's own ears, or the server's detector)."""
    realtime_sentiment: Literal["tool", "prefix"] = "tool"
    """Realtime models: the sentiment as a function called first (measured best), or the reply's first word."""
    realtime_first_audio_timeout_s: float = 5.0
    """Realtime models: longest wait for the reply's first audio before the cascaded brain answers, seconds."""
    azure_realtime_api_version: str = "2025-04-01-preview"
    """API version for azure-realtime:DEPLOYMENT (the endpoint and key are azure:'s)."""
    vision: bool = False
    """Send the camera frame at the end of the person's turn with the message (needs eyes.camera and
    a vision-capable remote model); the embedded model gets one line from the face detector instead."""
    auto_servers: tuple[str, ...] = AUTO_SERVERS
    """OpenAI-compatible base URLs that brain.model = "auto" asks for models, in this order."""
    auto_model_dirs: tuple[str, ...] = AUTO_MODEL_DIRS
    """Folders where brain.model = "auto" looks for a GGUF chat model when no server has one (run in-process)."""
    memory: Literal["conversation", "participant", "off"] = "conversation"
    """Facts a person gives about themselves, put back in every prompt: kept for the conversation,
    across a participant's conversations (stored in the SQLite record), or not at all. Always off
    with the paper profile."""
    memory_answers: Literal["auto", "rules", "model"] = "auto"
    """Who answers a short ask-back ("What's my name?"): 'rules' answer from the kept fact with no model
    call; 'model': the model does, with the facts in a system note; 'auto': the rules for a small model
    (under 2B parameters by name, e.g. the embedded SmolLM2), the model for a capable one (docs/brain.md)."""
    reply_format: Literal["auto", "json", "tagged"] = "auto"
    """How the model writes its reply: 'tagged' (the sentiment, a bar, the text: `sad|Oh no.`, about 6 tokens
    fewer before the first word), 'json' (the paper's fields), 'auto' (tagged for a capable model, JSON for a
    small one: the embedded SmolLM2, whose sentiments were worse tagged, or one under 2B by name). Profiles
    the tagged form cannot carry (paper, a Gesture or memory field) always get JSON (docs/latency.md)."""
    cut_replies: Literal["auto", "marked", "dropped"] = "auto"
    """How the model is shown a reply the person cut by talking over it (the record always keeps the words they
    heard): 'marked' (those words, then "[the person interrupted here]"), 'dropped' (that exchange left out of
    the prompt), 'auto' (dropped for a small model, which said the heard fragment again as its next reply;
    marked for a capable one; docs/brain.md)."""


@dataclass(frozen=True)
class EarsConfig:
    """Microphone, end-of-speech detection and speech-to-text."""

    mic: str = "default"
    """Input device name or index for sounddevice, or 'default'."""
    stt: Literal["whisper", "google", "openai"] = "whisper"
    vad: Literal["webrtc", "energy"] = "webrtc"
    vad_aggressiveness: int = 2
    end_silence_ms: int = 0
    """Silence that ends a turn; 0 takes the profile's value."""
    min_speech_ms: int = 250
    """Shorter bursts (clicks, coughs) don't start a turn."""
    max_utterance_ms: int = 15000
    no_speech_timeout_ms: int = 8000
    pre_roll_ms: int = 300
    whisper_model: str = "tiny.en"
    """'tiny.en' (bundled), 'base' (bundled, more accurate) or a path to a CTranslate2 model."""
    whisper_compute_type: str = "int8"
    whisper_threads: int = 2
    whisper_short_input: bool = True
    """Encode just the utterance (plus 1 s), not faster-whisper's 30 s window: same words, 3 to 5 times faster
    (`botson eval ears --whisper-window full|short`, docs/latency.md)."""
    language: str = "en"
    openai_base_url: str = ""
    openai_model: str = "whisper-1"
    openai_api_key_env: str = "OPENAI_API_KEY"
    """Environment variable holding the transcription API key (never the key itself)."""
    google_endpoint: str = ""
    """Google speech API URL; empty means speech_recognition's default (needs the network)."""
    google_key_env: str = "GOOGLE_SPEECH_KEY"
    """Environment variable holding a Google speech key; unset uses speech_recognition's shared key."""
    stt_timeout_s: float = 10.0
    """Longest wait for a network recogniser, seconds."""
    eager_transcribe: bool = True
    """Transcribe during pauses while the person speaks, so the transcript is ready at the end of speech."""
    vad_noise_gate_db: float = 6.0
    """Speech must stand this far above the tracked noise floor (steady noise never holds a turn open); 0 disables."""
    short_end_silence_ms: int = 0
    """Adaptive end of turn: a shorter end silence used when the eager transcript reads as finished
    (ends in . ? or !, 2+ words, last word not 'and', 'the', 'um'...); 0 takes the profile's (0 there: off)."""
    adaptive_end: bool = True
    """Allow the adaptive end (needs eager_transcribe); false always waits the full end silence."""
    turn_engine: Literal["model", "words", "silence"] = "model"
    """What ends a turn early or holds it open, where the profile allows an adaptive end (short_end_silence_ms
    > 0): 'model' (Smart Turn v3.2 with the transcript's last words, botson/ears/end_of_turn.py), 'words'
    (the transcript alone), 'silence' (the fixed end silence)."""
    max_end_silence_ms: int = 2000
    """With turn_engine 'model': the silence that ends a turn that is clearly unfinished."""
    unsure_end_silence_ms: int = 0
    """With turn_engine 'model': the silence that ends a turn the decision is unsure of (a level tone under
    finished words, an opener said alone); 0: 1200 ms (end_of_turn.UNSURE_SILENCE_MS)."""
    end_mark_min_p: float = 0.0
    """With turn_engine 'model': finished-looking words whose final mark Whisper gave a lower probability of
    ending the sentence wait the unsure silence; 0: off (measured: more finished turns wait than splits go)."""
    sure_mark_p: float = 0.0
    """With turn_engine 'model' and the profile's adaptive end: finished-looking words whose pitch ended level end
    at the short silence when Whisper gave their final mark at least this probability of ending the sentence
    (the recogniser then scores it). 0 (the default): off, they wait the unsure silence. On, 0.8 is the best
    threshold (end_of_turn.SURE_MARK_P): 18 of 70 long waits go, for 2 more splits in 102 paused sentences, so
    it stays off while the target is no split (`botson eval ears --turns`, docs/latency.md, Session 8)."""
    speculative_reply: bool = True
    """Start the reply on the eager pause transcript during the end silence, shown only once the end
    is confirmed on the same audio (needs eager_transcribe; never with the paper profile). See docs/latency.md."""
    pause_snapshot_ms: int = 100
    """Silence after which the eager pause snapshot is taken when the speculative reply or the end-of-turn
    decision needs its words early (20 to 200, whole 20 ms frames): the reply starts this much sooner
    than at the endpointer's 200 ms tail (docs/latency.md, "Session 5")."""
    pause_quiet_db: float = 35.0
    """For the speculative reply's early snapshot: a voiced frame this far below the utterance's loud level
    counts as silence, so the snapshot does not wait out the VAD's 100 to 140 ms hangover after the voice
    fades (ears/quiet.py; the end of the turn still waits the VAD's silence); 0: the VAD's silence only."""
    duplex: Literal["auto", "half", "full"] = "half"
    """'half': the mic is muted while the robot speaks (the paper's; the default until full duplex has been
    tried on a Pi). 'full': it keeps listening and the person can interrupt (barge-in); needs an echo-free
    mic (an echo canceller), else falls back to half. 'auto': full when the mic is echo-free and the
    profile is not the paper's."""
    echo_cancel: Literal["webrtc+speex", "webrtc", "speex", "none"] = "webrtc+speex"
    """Echo canceller between the mic and the VAD, fed with what the speaker plays: 'webrtc' (livekit),
    'speex' (libspeexdsp, linear), 'webrtc+speex' (WebRTC for the barge-in detector, speex for the words
    the recogniser hears over the robot: WebRTC ducks a new voice) or 'none'. Without one: half-duplex."""
    barge_in_min_speech_ms: int = 250
    """While Botson speaks, this much voiced, pitched speech counts as the person cutting in (shorter: a noise)."""
    rejoin_within_ms: int = 1500
    """Full duplex: the person going on over the reply this soon after their last word (the voice has only just
    started: they were pausing mid-sentence, 'I want to learn.' | 'how to dance') rejoins their turn: the reply
    stops, leaves what the model sees, and the whole sentence is answered. Later words are a new turn. The same
    window bounds the join of a turn whose reply the person heard no word of (cut while the robot was thinking or
    within its first word): within it their words wait for the rest; later, the new words are a new turn, and the
    unanswered question stays in the history (marked for a capable model). 0: never rejoin, and the no-word join
    has no time limit (as before the window). Measured with `python -m botson.conversation.heard_duplex`
    (docs/latency.md, "Session 9 (issue 12): full duplex rejoins a turn answered too soon", and its session 10
    paragraph on the no-word join)."""
    rejoin_words: Literal["audio", "text"] = "audio"
    """How a rejoined turn's words are made: 'audio' transcribes the first half's audio and the continuation as
    one utterance, 'text' joins the two transcripts (measured with heard_duplex --policy)."""
    take_back_min_speech_ms: int = 200
    """Half duplex: after the end of the turn, before the voice starts, this much voiced, pitched speech takes the
    end back (the person only paused: the reply is dropped, the words join the utterance). 0: never."""
    first_word_after_end_ms: int = 200
    """Half duplex with the take-back: the voice never starts sooner than this after the end of the turn. A reply
    ready at the end (the speculative one, after a long wait) would else start at once, before a person who goes on
    40 ms later could be heard (a burst holds the voice after 60 ms of voiced, pitched speech). Never past 1.12 s
    of silence (take_back.HELD_PAUSE_MS): after the unsure 1.2 s wait the voice starts when ready. Measured with
    `python -m botson.conversation.heard_turns` (docs/latency.md, "Session 8")."""


@dataclass(frozen=True)
class VoiceConfig:
    """Text-to-speech and the speaker."""

    tts: Literal["profile", "piper", "espeak", "openai"] = "profile"
    """'profile' takes the profile's voice."""
    speaker: str = "default"
    """Output device name or index for sounddevice, or 'default'."""
    espeak_voice: str = ""
    espeak_rate_wpm: int = 0
    espeak_pitch: int = -1
    openai_base_url: str = ""
    openai_model: str = "tts-1"
    openai_voice: str = "alloy"
    realtime_voice: str = "marin"
    """The realtime model's voice (brain.model = realtime:... or azure-realtime:...)."""
    openai_api_key_env: str = "OPENAI_API_KEY"
    """Environment variable holding the speech API key (never the key itself)."""
    tts_timeout_s: float = 20.0
    """Longest wait for a network synthesizer, seconds."""
    threads: int = 2
    """onnxruntime intra-op threads for piper, spin-wait off; 0 takes onnxruntime's default (one per
    core, spinning). 2 by measurement (python -m botson.voice.bench_threads, 2-core host, medians of
    7 to 9 runs of 4 sentences, alone and beside 2 CPU hogs): 2 threads without spinning were fastest
    or tied everywhere; at load 8 they took 34 to 48 % less time than the default and 12 to 33 % less
    than 1 thread, at load 3 10 to 18 % less than the default; spinning gave the gain back under load."""


@dataclass(frozen=True)
class BodyConfig:
    """Which body plays the gestures."""

    uri: str = "sim://"
    """'sim://', 'none://' (voice only), 'serial:///dev/ttyACM0', 'serial://auto', 'firmware-sim://'."""
    seed: int = -1
    """Seed for gesture randomization (-1: random each play)."""
    timed_to_speech: bool = False
    """Start the gesture with each sentence's words, stretched, looped or cut to that sentence's audio, and cut
    it back to rest when the voice ends (false: the paper's way, it plays once, whole, from the sentiment)."""


@dataclass(frozen=True)
class FaceConfig:
    """The robot's face: eyes and a mouth showing the sentiment, blinking, the mouth moving while it speaks."""

    kind: Literal["none", "web", "oled", "screen"] = "none"
    """'none', 'web' (drawn on the web page beside the body), 'oled' (SSD1306/SH1106 over I2C), 'screen' (full
    screen on an HDMI/DSI display, through its Linux framebuffer)."""
    oled_driver: Literal["ssd1306", "sh1106"] = "ssd1306"
    i2c_port: int = 1
    i2c_address: int = 0x3C
    framebuffer: str = "/dev/fb0"
    """screen: the display's framebuffer device (/dev/fbN)."""
    fps: float = 15.0
    """Frames a second drawn on the OLED or the screen."""


@dataclass(frozen=True)
class TriggerConfig:
    """What starts a conversation."""

    kind: Literal["keyboard", "gpio", "web", "always", "hands-free", "presence"] = "keyboard"
    """'hands-free': Botson listens all the time; speaking to it starts a conversation.
    'presence': a face in front of the camera for presence_ms starts one, listened to hands-free (no button)
    until nobody has been there for absent_ms."""
    gpio_pin: int = 17
    """BCM pin of the push-button (wired to ground, internal pull-up)."""
    quiet_s: float = 20.0
    """Hands-free: a conversation ends after this long with nobody speaking, seconds."""
    presence_ms: int = 1000
    """presence: a face seen this long (in most frames) starts a conversation."""
    absent_ms: int = 8000
    """presence: nobody seen this long ends the conversation."""


@dataclass(frozen=True)
class EyesConfig:
    """The camera and the face detector (off by default: no frame is taken unless camera is set)."""

    camera: str = ""
    """'' (off), 'camera:0' (OpenCV/V4L2 index or /dev/videoN), 'picamera:', 'video:FILE' ('?loop': again and again), 'folder:DIR'."""
    detector: Literal["mediapipe", "mediapipe-short", "haar"] = "mediapipe"
    """mediapipe's full-range model (found every face of the test set), its short-range model, or OpenCV's Haar cascade."""
    min_score: float = 0.6
    """Detections scoring below this are dropped (a blurred background gave one at 0.5)."""
    track: bool = False
    """Turn the neck to the person in front (needs a body that speaks protocol 2, or sim://)."""
    mount: Literal["head", "body"] = "head"
    """Where the camera sits: on the head (it turns with the neck) or fixed on the body."""
    fov_deg: float = 62.0
    """Horizontal field of view of the camera (Pi camera v2: 62)."""
    fps: float = 10.0
    """Frames a second the eyes take."""
    width: int = 320
    """Frames are scaled to this width before detection."""


@dataclass(frozen=True)
class RecordConfig:
    """Where turns are logged."""

    path: str = ""
    """SQLite file; empty means DATA_DIR/botson.sqlite."""
    keep_audio: bool = False

    def sqlite_path(self) -> Path:
        """The log file's path, defaults applied."""
        return Path(self.path).expanduser() if self.path else data_dir() / "botson.sqlite"


@dataclass(frozen=True)
class WebConfig:
    """The local web page."""

    host: str = "127.0.0.1"
    port: int = 8765
    token_env: str = "BOTSON_WEB_TOKEN"


@dataclass(frozen=True)
class Config:
    """All of botson.toml."""

    profile: str = "botson"
    """'botson' (tuned for small local models), 'paper' (the seed's system), or a path to a profile TOML."""
    brain: BrainConfig = field(default_factory=BrainConfig)
    ears: EarsConfig = field(default_factory=EarsConfig)
    voice: VoiceConfig = field(default_factory=VoiceConfig)
    body: BodyConfig = field(default_factory=BodyConfig)
    trigger: TriggerConfig = field(default_factory=TriggerConfig)
    record: RecordConfig = field(default_factory=RecordConfig)
    web: WebConfig = field(default_factory=WebConfig)
    face: FaceConfig = field(default_factory=FaceConfig)
    eyes: EyesConfig = field(default_factory=EyesConfig)


def find_config_file(explicit: str | None = None) -> Path | None:
    """The config file to use: --config, $BOTSON_CONFIG, ./botson.toml, or none."""
    candidate = explicit or os.environ.get(CONFIG_ENV)
    if candidate:
        path = Path(candidate).expanduser()
        if not path.is_file():
            raise ConfigError(f"config file {path} not found")
        return path
    local = Path("botson.toml")
    return local if local.is_file() else None


def load_config(path: str | Path | None = None, overrides: dict[str, Any] | None = None) -> Config:
    """Read and validate botson.toml (or defaults), then apply dotted overrides like {'body.uri': 'none://'}."""
    table: dict[str, Any] = {}
    file = find_config_file(str(path) if path else None)
    if file:
        try:
            table = tomllib.loads(file.read_text(encoding="utf-8"))
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"{file}: not valid TOML ({exc})") from None
        except UnicodeDecodeError:
            raise ConfigError(f"{file}: not a text file in UTF-8; save it as UTF-8 text") from None
        except OSError as exc:
            raise ConfigError(f"{file}: cannot read it ({exc.strerror or exc})") from None
    for dotted, value in (overrides or {}).items():
        *parents, leaf = dotted.split(".")
        node = table
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    where = f"{file}: " if file else ""
    try:
        return build(Config, table)
    except ConfigError as exc:
        raise ConfigError(f"{where}{exc}") from None
