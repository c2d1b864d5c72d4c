"""Authenticated commands: only this run's controller drives the vehicle. No ROS imports.

The Fast DDS of our wheels has no DDS-Security and rclpy 7.1.6 gives no publisher identity per sample,
so the proof travels with the sample (docs/topics.md, "Authenticated commands"):

* **the key**: 32 random bytes made by the bring-up for each run (`new_key`) and handed only to the
  processes that hold a plant or a controller, through an inherited pipe (`FLATSERVO_COMMAND_KEY_FD`, read
  once and closed: never a ROS parameter, never a file on disk, never on a command line). A standalone node
  reads it from `FLATSERVO_COMMAND_KEY_FILE`, a file only its owner may read (refused otherwise).
* **the tag**: HMAC-SHA256 (truncated to 128 bits) over a domain string, the topic the sample is for (so a
  sample for /uav1 is no sample for /uav2), the frame, the stamp, a sequence number and the six doubles
  of the AccelStamped, carried in `header.frame_id` after the frame: `base_link;auth=v1:SEQ:TAG`
  (standard message type; `ros2 topic echo` shows it).
* **freshness**: the verifier accepts a sample only if its sequence number is above the last accepted one
  and its stamp not older (a replay of this run's own samples is refused; one of another run fails the tag).

What it protects: the command path against any participant without the key (a node on the ground, a
replayed bag, a tool that copies stamps and tags). What it does not: a process that holds the key (the
composed container holds the camera and detector too), a compromised host (root reads the pipe or the
memory), eavesdropping (nothing is encrypted), or a flood that delays the controller's own samples (the
plant's failsafe: flatservo_sim.failsafe).
"""
from __future__ import annotations

import hmac
import os
import secrets
import stat
import struct

KEY_BYTES = 32
TAG_BYTES = 16
ENV_FD = "FLATSERVO_COMMAND_KEY_FD"
ENV_FILE = "FLATSERVO_COMMAND_KEY_FILE"
MARK = ";auth=v1:"
_DOMAIN = b"flatservo/controller/command/v1\x00"
_BODY = struct.Struct("<qQ6d")

ACCEPTED, FORGED, REPLAY, DUPLICATE = "accepted", "forged", "replay", "duplicate"


class CommandKeyError(RuntimeError):
    """The key could not be read, or its file is readable by others (the node refuses to start)."""


def new_key() -> bytes:
    return secrets.token_bytes(KEY_BYTES)


_cached: list = []


def load_key(environ=None) -> bytes | None:
    """This process's command key, or None (commands unauthenticated). Read once per process (a container
    holds a plant and a controller): from the inherited pipe FLATSERVO_COMMAND_KEY_FD (closed after), else
    from FLATSERVO_COMMAND_KEY_FILE (owner-only: mode 0600 or stricter). Both variables are then removed from
    the environment, so that a child process inherits neither."""
    env = os.environ if environ is None else environ
    if _cached and environ is None:
        return _cached[0]
    key = None
    fd, path = env.pop(ENV_FD, None), env.pop(ENV_FILE, None)
    if fd is not None:
        try:
            fdn = int(fd)
            chunks = []
            while True:
                b = os.read(fdn, 4096)
                if not b:
                    break
                chunks.append(b)
            os.close(fdn)
        except (ValueError, OSError) as exc:
            raise CommandKeyError(f"{ENV_FD}={fd!r}: cannot read the command key ({exc})") from None
        key = b"".join(chunks)
    elif path:
        try:
            st = os.stat(path)
        except OSError as exc:
            raise CommandKeyError(f"{ENV_FILE}={path!r}: {exc}") from None
        if st.st_mode & (stat.S_IRWXG | stat.S_IRWXO):
            raise CommandKeyError(f"{ENV_FILE}={path!r} is readable by others (mode {stat.S_IMODE(st.st_mode):o}): "
                            "chmod 600 it")
        with open(path, "rb") as f:
            key = f.read().strip()
        if len(key) == 2 * KEY_BYTES:  # hex, as `python -c 'import secrets; print(secrets.token_hex(32))'` writes it
            try:
                key = bytes.fromhex(key.decode())
            except ValueError:
                pass
    if key is not None and len(key) < 16:
        raise CommandKeyError(f"the command key has {len(key)} bytes; at least 16 are needed")
    if environ is None:
        _cached.append(key)
    return key


def key_pipe(key: bytes) -> int:
    """The read end of a pipe that holds `key` (for subprocess pass_fds; the caller closes it after the start)."""
    r, w = os.pipe()
    os.write(w, key)
    os.close(w)
    return r


class _Tagger:
    """The tag: HMAC-SHA256 (first TAG_BYTES) over the domain string, scope, frame, stamp, sequence number and the
    six doubles (docs/topics.md), with the HMAC state after the constant prefix (domain, scope, frame) kept per frame."""

    def __init__(self, key: bytes, scope: str):
        self.key, self.scope, self._base = key, scope, {}

    def __call__(self, frame: str, stamp_ns: int, seq: int, doubles) -> bytes:
        base = self._base.get(frame)
        if base is None:
            if len(self._base) > 64:  # (frames are few; a flood of made-up ones must not grow this)
                self._base.clear()
            base = self._base[frame] = hmac.new(self.key, b"".join((_DOMAIN, self.scope.encode(), b"\x00", frame.encode(),
                                                                    b"\x00")), "sha256")
        h = base.copy()
        h.update(_BODY.pack(stamp_ns, seq, *doubles))
        return h.digest()[:TAG_BYTES]


def split_frame(frame_id: str) -> tuple[str, int | None, str | None]:
    """frame_id -> (frame, sequence number, tag hex); (frame_id, None, None) without an auth suffix."""
    frame, mark, rest = frame_id.partition(MARK)
    if not mark:
        return frame_id, None, None
    seq, _, tag = rest.partition(":")
    try:
        return frame, int(seq), tag
    except ValueError:
        return frame, None, None


class CommandSigner:
    """The controller's side: frame_id for each sample, with the next sequence number and its tag."""

    def __init__(self, key: bytes, scope: str, frame: str):
        self.key, self.scope, self.frame, self.seq = key, scope, frame, 0
        self._tag = _Tagger(key, scope)

    def frame_id(self, stamp_ns: int, doubles) -> str:
        self.seq += 1
        return f"{self.frame}{MARK}{self.seq}:{self._tag(self.frame, stamp_ns, self.seq, doubles).hex()}"


class CommandVerifier:
    """The plant's side: `check(stamp_ns, frame_id, doubles)` -> ACCEPTED, FORGED (no tag, or not this key's),
    REPLAY (a valid tag, but not newer than the last accepted sample) or DUPLICATE (the last accepted sample
    again, byte for byte: a relay). Counts each."""

    def __init__(self, key: bytes, scope: str):
        self.key, self.scope = key, scope
        self._tag = _Tagger(key, scope)
        self.last_seq, self.last_stamp, self.last_tag = 0, None, None
        self.counts = {ACCEPTED: 0, FORGED: 0, REPLAY: 0, DUPLICATE: 0}

    def check(self, stamp_ns: int, frame_id: str, doubles) -> str:
        frame, seq, tag = split_frame(frame_id)
        verdict = FORGED
        if seq is not None and tag is not None and len(tag) == 2 * TAG_BYTES:
            want = self._tag(frame, stamp_ns, seq, doubles).hex()
            if hmac.compare_digest(want, tag):
                if seq == self.last_seq and tag == self.last_tag:
                    verdict = DUPLICATE
                elif seq <= self.last_seq or (self.last_stamp is not None and stamp_ns < self.last_stamp):
                    verdict = REPLAY
                else:
                    verdict = ACCEPTED
                    self.last_seq, self.last_stamp, self.last_tag = seq, stamp_ns, tag
        self.counts[verdict] += 1
        return verdict
