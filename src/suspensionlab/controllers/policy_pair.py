"""A shipped policy: ``<name>.safetensors`` and ``<name>.json`` (how it was made), one pair.

`train --export` and `sweep --export` write a policy file and the JSON that describes
it. The JSON records the policy file's sha256 (`POLICY_SHA_KEY`), so that the two can be
told to belong together, and the pair is replaced as a whole (`common.fileset`, the JSON
last): after an error or a SIGKILL the folder holds the old pair or the new one, never
one policy beside another's JSON (a kill in the middle leaves a journal that the next
export finishes, `recover`). The files are the user's outputs: a member that is a
symlink is written through; links that lead to two folders are refused before any work
(`check_pair`).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from ..common import fileset

POLICY_SHA_KEY = "policy_sha256"
"""The JSON's field with the sha256 of the policy file's bytes (None: no policy file)."""


def pair_names(name: str) -> tuple[str, str]:
    """The policy file and its JSON of shipped policy `name` (the JSON, the index, last)."""
    return f"{name}.safetensors", f"{name}.json"


def pair_tag(name: str) -> str:
    """The `common.fileset` tag of the pair (its journal folders: ``.<name>.policy.*``)."""
    return f"{name}.policy"


def check_pair(folder: str | Path, name: str, field: str) -> None:
    """`InputError` naming `field` unless the pair `name` can be replaced as a whole in
    `folder` (`common.fileset.set_folder`); nothing is created."""
    fileset.set_folder(folder, pair_names(name), field)


def recover(folder: str | Path, name: str) -> str | None:
    """Finish a replacement of pair `name` that a kill interrupted; one line on what was
    done, None if there was nothing to do."""
    return fileset.recover(folder, pair_tag(name), follow=pair_names(name))


def write_policy_pair(folder: str | Path, name: str, policy: bytes | None, info: dict) -> dict:
    """Replace the pair `name` in `folder` as a whole: the policy file's bytes `policy` and
    `info` as its JSON (with `POLICY_SHA_KEY` added). With `policy` None the JSON alone is
    the new pair: an old policy file of that name goes with the old pair.

    Returns
    -------
    dict
        The JSON written.
    """
    policy_name, json_name = pair_names(name)
    info = {**info, POLICY_SHA_KEY: None if policy is None else
            hashlib.sha256(policy).hexdigest()}
    text = (json.dumps(info, indent=2) + "\n").encode()
    with fileset.replace_set(folder, pair_tag(name), follow=pair_names(name)) as staging:
        names = [json_name]
        if policy is not None:
            staging.file(policy_name).write_bytes(policy)
            names.insert(0, policy_name)
        staging.file(json_name).write_bytes(text)
        staging.commit(names, remove=[policy_name])
    return info
