"""A sweep's plan: its cases (every combination of `--vary` values) and what each one needs to run.

A case's id is a hash of what decides its result (`case_id`): the settings off their
defaults, the probes, arch, precision and the hash of tisph's own code
(`tisph.files.source_hash`).  A case whose directory holds a finished summary.json
of the same code is done (`finished_summary`); one that was interrupted continues
from its checkpoint (`job_for`).  The labels and messages of tisph.sweep and
tisph.sweep_report share `say`, `short` and `fmt`.
"""
from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .config import PARAM_BY_KEY, ConfigError, Settings, load_settings, parse_override
from .files import source_hash

FINISHED = ("ok", "unstable")  # statuses of a run that is done; anything else runs (again)


def say(text: str) -> None:
    """Progress and notices go to stderr."""
    print(text, file=sys.stderr, flush=True)


def short(key: str) -> str:
    """A key without its section: resolution.dp -> dp."""
    return key.split(".", 1)[1]


def fmt(value: Any) -> str:
    """A setting as shown in labels: 0.02, true, sps."""
    return f"{value:g}" if isinstance(value, float) else str(value).lower() if isinstance(value, bool) else str(value)


def parse_vary(text: str) -> tuple[str, list]:
    """`section.key=v1,v2,...` -> (key, checked values)."""
    if "=" not in text:
        raise ConfigError(f"--vary {text!r}: expected SECTION.KEY=V1,V2,... e.g. resolution.dp=0.02,0.01")
    key, raw = (s.strip() for s in text.split("=", 1))
    if key not in PARAM_BY_KEY:
        close = difflib.get_close_matches(key, list(PARAM_BY_KEY), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ConfigError(f"--vary {key}: unknown key{hint}; `tisph keys` lists every key")
    param = PARAM_BY_KEY[key]
    items = [v.strip() for v in raw.split(",")]
    if not raw or any(not v for v in items):
        raise ConfigError(f"--vary {text!r}: expected {key}=V1,V2,... with no empty value; "
                          f"{key} must be {param.allowed()}")
    values = []
    for item in items:
        value = param.check(parse_override(f"{key}={item}")[1], "--vary ")
        if value in values:
            raise ConfigError(f"--vary {key}: the value {item} is given twice")
        values.append(value)
    return key, values


def toml_value(value: Any) -> str:
    """A checked setting as TOML text for `--set key=value`."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    return json.dumps(value)  # a TOML basic string


@dataclass
class Case:
    index: int
    varied: dict[str, Any]
    overrides: dict[str, Any]
    settings: Settings
    id: str
    dir: Path
    result: dict = field(default_factory=dict)  # summary, returncode, ... once known
    ran_now: bool = False
    source: str = ""  # the source hash its id was made with (what its summary.json must record)

    @property
    def label(self) -> str:
        return " ".join(f"{short(k)}={fmt(v)}" for k, v in self.varied.items()) or "base"


def case_id(settings: Settings, arch: str, precision: str, source: str | None = None) -> str:
    """A hash of what decides a run's result: every key off its declared default, the probes,
    arch, precision and the code (`source`, default: this code's `source_hash()`).

    Keys at their default are left out so that a key added to the solver later (at a
    default that keeps the old behaviour) leaves the id of a case unchanged; its code
    hash changes all the same, so after any change to tisph the cases run again.
    """
    values = {k: v for k, v in settings.values.items() if k not in PARAM_BY_KEY or v != PARAM_BY_KEY[k].default}
    blob = {"values": values, "probes": [p.__dict__ for p in settings.probes], "arch": arch,
            "precision": precision, "source": source or source_hash()}
    return hashlib.sha256(json.dumps(blob, sort_keys=True, default=str).encode()).hexdigest()[:12]


def plan(scene: Path, base: dict[str, Any], varies: list[tuple[str, list]], out_dir: Path, arch: str,
         precision: str, source: str | None = None) -> list[Case]:
    """Every combination, each validated as a whole scene (a bad combination is an input error)."""
    source = source or source_hash()
    keys = [k for k, _ in varies]
    for k in keys:
        if keys.count(k) > 1:
            raise ConfigError(f"--vary {k}: given twice; list all its values in one --vary")
        if k in base:
            raise ConfigError(f"--vary {k}: also given by --set, --dp or --t-end; give it in one place")
    cases = []
    for i, combo in enumerate(itertools.product(*[v for _, v in varies])):
        varied = dict(zip(keys, combo))
        overrides = {**base, **varied}
        try:
            s = load_settings(scene, overrides)
        except ConfigError as e:
            if not varied:
                raise
            label = " ".join(f"{k}={toml_value(v)}" for k, v in varied.items())
            raise ConfigError(f"--vary case {label}: {e}") from None
        cid = case_id(s, arch, precision, source)
        cases.append(Case(i, varied, overrides, s, cid, out_dir / "cases" / cid, source=source))
    return cases


def finished_summary(case_dir: Path, source: str | None = None) -> dict | None:
    """The summary of a finished run in `case_dir` (of the code with this source hash, if given), or None."""
    try:
        summary = json.loads((case_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    if source is not None and summary.get("source_hash") != source:
        return None  # other code's (or older code's, which recorded none): not this code's result
    return summary if summary.get("status") in FINISHED else None


def status_of(case_dir: Path) -> str | None:
    """The status in `case_dir`'s summary.json, finished or not (None: no readable summary)."""
    try:
        return json.loads((case_dir / "summary.json").read_text()).get("status")
    except (OSError, ValueError, AttributeError):
        return None


def _interrupted(case_dir: Path) -> bool:
    return status_of(case_dir) == "interrupted" and (case_dir / "checkpoint.h5").exists()


def job_for(case: Case, scene: Path, arch: str, precision: str, threads: int | None) -> dict:
    """What a worker needs to run one case: the command, where, and how many CPU threads."""
    if _interrupted(case.dir):
        args = ["run", "--resume", str(case.dir), "--arch", arch]
    else:
        args = ["run", str(scene), "--out", str(case.dir), "--arch", arch, "--precision", precision, "--force"]
        for k, v in case.overrides.items():
            args += ["--set", f"{k}={toml_value(v)}"]
    return {"id": case.id, "dir": str(case.dir), "args": args, "threads": threads,
            "case": {"varied": case.varied, "overrides": case.overrides, "label": case.label,
                     "source_hash": case.source}}
