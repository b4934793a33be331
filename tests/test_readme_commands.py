"""Every command in the README's command-line block and in every ``--help`` runs as written
(issue 20), with the training and test sizes shrunk so that the suite stays short: touch
events to 3, attempts to 4, trials and samples to 2, seeds to 1; ``compile`` on the numpy
target. Commands run in order in one folder,
each ``--out`` fresh (an example stands for a new run). The README's study commands name
existing scripts and options those scripts accept."""
from __future__ import annotations

import os
import pathlib
import re
import shlex
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
# `neurocausal study` finds studies/ in a source checkout; an installed (non-editable) package,
# as in CI, is told where they are (the README says so for that case)
ENV = {**os.environ, "NEUROCAUSAL_STUDIES": str(ROOT / "studies")}
SHRINK = {"--touch-events": "3", "--attempts": "4", "--trials": "2", "--sample": "2", "--seeds": "1"}


def _nc(*args):
    return subprocess.run([sys.executable, "-m", "neurocausal", *args], capture_output=True, text=True, timeout=120)


def readme_commands() -> list:
    text = (ROOT / "README.md").read_text()
    sec = text[text.index("## The command line"):]
    block = re.search(r"```bash\n(.*?)```", sec, re.S).group(1)
    return [line.strip() for line in block.splitlines() if line.strip().startswith("neurocausal ")]


def help_examples() -> list:
    out = []
    helps = [_nc("--help").stdout] + [_nc(c, "--help").stdout for c in
                                      ("demo", "train", "evaluate", "workspace", "world", "probe", "study", "compile")]
    for h in helps:
        if "examples:" in h or "example:" in h:
            tail = h[h.index("example"):]
            out += [line.strip() for line in tail.splitlines()[1:] if line.strip().startswith("neurocausal ")]
    return out


def shrink(cmd: str, tmp: pathlib.Path) -> str:
    words = shlex.split(cmd.split("#")[0])
    for i, w in enumerate(words[:-1]):
        if w in SHRINK:
            words[i + 1] = SHRINK[w]
        if w == "--out" and words[1] in ("train",):
            (tmp / words[i + 1]).unlink(missing_ok=True)       # a fresh run
        if w == "--out" and words[1] == "study":
            words[i + 1] = str(tmp / "study_out")
    if words[1] == "evaluate" and "--trials" not in words and "--placements" not in words:
        words += ["--trials", "2"]
    if words[1] == "compile" and "--codegen" not in words:
        words += ["--codegen", "numpy"]     # a Cython compile of every network takes minutes
    if words[1] == "study" and "--out" not in words:
        words += ["--out", str(tmp / "study_out")]
    redirect = ""
    if ">" in words:
        k = words.index(">")
        words, redirect = words[:k], f" > {shlex.quote(words[k + 1])}"
    return " ".join(shlex.quote(w) for w in [sys.executable, "-m", "neurocausal", *words[1:]]) + redirect


def test_readme_and_help_commands_run(tmp_path):
    cmds = readme_commands() + help_examples()
    assert len(cmds) >= 12 and not any(c.startswith("neurocausal demo") for c in cmds)
    seen = set()
    for cmd in cmds:
        line = shrink(cmd, tmp_path)
        if line in seen:
            continue
        seen.add(line)
        out = subprocess.run(line, shell=True, cwd=tmp_path, capture_output=True, text=True, timeout=600, env=ENV)
        assert out.returncode == 0, f"{cmd}\n{out.stderr[-2000:]}"


def test_readme_study_commands_name_real_scripts_and_options():
    text = (ROOT / "README.md").read_text()
    cmds = re.findall(r"`python (studies/\w+\.py)([^`]*)`", text)
    assert cmds
    for script, args in cmds:
        assert (ROOT / script).exists(), script
        helptext = subprocess.run([sys.executable, str(ROOT / script), "--help"], capture_output=True, text=True,
                                  timeout=120).stdout
        for flag in re.findall(r"--[\w-]+", args):
            assert flag in helptext, f"{script}: {flag}"
