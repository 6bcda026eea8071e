"""A study's fingerprint: everything its numbers depend on beyond the study file's text.

The study file's own meaning is its canonical form
(:meth:`motoride.study.definition.Study.canonical`); the fingerprint adds the content
of what it names and the code that computes it::

    {"motoride": "0.2.0",
     "inputs": [{"what": "model file", "name": "user_car.py", "sha256": "...",
                 "source_sha256": "..."},
                {"what": "[road] file", "name": "road.csv", "sha256": "..."},
                {"what": "params", "name": "car.toml", "sha256": "..."}]}

Contents, never paths: a copy of the same files elsewhere has the same fingerprint,
and a file edited in place has another.  A model is fingerprinted by what its numbers
come from (:func:`motoride.models.loading.content_of`): a model file by its text, a
generated module named by path by its text, a shipped model ("quarter_car") by the
text of its shipped generated module (so the same text named by path is the same
model).  Names are kept for messages only.

A study store records the fingerprint it was made with, and so does
``optimize --out`` in ``optimum.json``; :func:`changed` says, in words, what differs.
"""

from __future__ import annotations

import hashlib
import json

__all__ = ["changed", "digest", "entry", "fingerprint"]

_WHAT = {
    "model file": "the model file",
    "generated module": "the generated module",
    "model": "the model",
    "[road] file": "the road profile ([road] file)",
    "params": "the parameter file (params)",
}


def digest(text: str) -> str:
    """The sha256 of ``text`` as UTF-8 (of a file's bytes, for the text it was read as)."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def entry(what: str, name: str, text: str) -> dict[str, str]:
    """The fingerprint of one file a study names: its role, its name and its content."""
    return {"what": what, "name": name, "sha256": digest(text)}


def fingerprint(inputs, **more) -> dict:
    """The fingerprint of a study whose named files are ``inputs`` (:func:`entry`, and the
    model's :func:`~motoride.models.loading.content_of`), as it reads back from JSON;
    ``more`` adds keys (``optimize --out`` adds the study's own digest)."""
    from motoride import __version__

    data = {"motoride": __version__, "inputs": [dict(i) for i in inputs], **more}
    return json.loads(json.dumps(data, sort_keys=True))


def _label(item: dict) -> str:
    what = _WHAT.get(item.get("what", ""), f"the {item.get('what', 'input')}")
    return f"{what} {item.get('name', '?')}"


def changed(recorded: object, current: dict, since: str = "the store was made") -> str | None:
    """What differs between a ``recorded`` fingerprint and the ``current`` one, in one
    phrase, or None when they are the same.  Contents are compared, never names: a model
    named another way (a shipped name, its generated module by path) with the same
    content is the same model.  ``since`` says when ``recorded`` was made."""
    if not isinstance(recorded, dict) or not isinstance(recorded.get("inputs"), list):
        return f"its fingerprint is damaged, so what it was made from is unknown ({since})"
    old_version, new_version = recorded.get("motoride"), current.get("motoride")
    if old_version != new_version:
        return (
            f"it was made by motoride {old_version}, this is motoride {new_version}, whose "
            "numbers may differ"
        )
    old = _by_role(i for i in recorded["inputs"] if isinstance(i, dict))
    new = _by_role(current["inputs"])
    for role in dict.fromkeys([*new, *old]):
        before, now = old.get(role), new.get(role)
        if before is None:
            return f"the study now names {_label(now)}, which it did not when {since}"
        if now is None:
            return f"the study no longer names {_label(before)}, which it did when {since}"
        if _content(before) == _content(now):
            continue
        if before.get("what") != now.get("what"):
            return (
                f"the study's model is {_label(now)}, not {_label(before)} as when {since}, "
                "and their contents differ"
            )
        if before.get("name") == now.get("name"):
            return f"{_label(now)} changed since {since} (its content, not its path)"
        return (
            f"{_label(now)} differs in content from {before.get('name', '?')}, which it was "
            f"when {since} (the content counts, not the path)"
        )
    if recorded.get("study") != current.get("study"):
        return f"the study file's settings changed since {since}"
    return None


_MODELS = ("model file", "generated module", "model")


def _by_role(items) -> dict[str, dict]:
    """Inputs by what they are to the study: ``"model"`` for any kind of model."""
    return {("model" if i.get("what") in _MODELS else i.get("what")): i for i in items}


def _content(item: dict) -> tuple:
    return item.get("sha256"), item.get("source_sha256")
