"""Every command of the README and of the user guide's examples, run as a test (issue 20: the
user guide's gate example used a dx the preflight refuses, and nothing noticed).

Each ``hydrosph ...`` line of a ``bash`` or ``console`` block is checked against the code:

- ``run``: validated (``hydrosph validate`` with the same options: the config, the plan and
  the whole preflight, so a refused dx or dt fails here); run for real when it is small (under
  ``QUICK`` particle-steps), else, when a later example reads its output, coarsened (a
  stand-in: dx and dt k times larger) to the time the examples reading it need.
- ``plan``: with ``--no-compile``; ``study``: ``--dry-run`` and every variant's preflight.
- ``validate``, ``compare``, ``export``, ``plot``, ``status``, ``plugins``, ``schema``: as
  written, on the outputs the examples before them made.
- A ``console`` example shows what it prints: its exit code must be the one its output implies
  (``error:`` 2, ``run failed`` 1, else 0), each ``error:`` / ``run failed`` line it shows must
  be what the code prints, and a ``validate`` or ``plan`` example's first line must match.

Synopsis lines (``hydrosph validate CONFIG | ...``, ``hydrosph run ... --set``) are not
examples and are skipped.
"""

from __future__ import annotations

import re
import shlex
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from hydrosph.cli import main

ROOT = Path(__file__).resolve().parents[1]
DOCS = ("README.md", "docs/user-guide.md", "docs/own-problem.md")
#: a run with fewer particle-steps than this is run as written
QUICK = 2.0e6
#: a stand-in run, whose output a later example reads: at least this many steps, at most
#: about this many particles
STAND_IN_STEPS, STAND_IN_PARTICLES = 20, 1000


@dataclass
class Example:
    doc: str
    line: int
    argv: list[str]
    shown: list[str] = field(default_factory=list)  # what a console example prints
    console: bool = False

    @property
    def id(self) -> str:
        return f"{self.doc}:{self.line}:{' '.join(self.argv[:2])}"

    @property
    def expected_exit(self) -> int:
        if any(s.startswith("error:") for s in self.shown):
            return 2
        return 1 if any(s.startswith("run failed") for s in self.shown) else 0


def _commands(text: str) -> list[tuple[int, str, list[str]]]:
    """(line, command, the lines shown after it) of a code block, continuation lines joined."""
    out, lines = [], text.split("\n")
    k = 0
    while k < len(lines):
        line = lines[k].strip()
        start = k
        while line.endswith("\\") and k + 1 < len(lines):
            k += 1
            line = line[:-1] + " " + lines[k].strip()
        k += 1
        if not line.startswith("$ ") and not line.startswith("hydrosph ") and "&&" not in line:
            if out and lines[start].strip() and not lines[start].startswith("#"):
                out[-1][2].append(lines[start].strip())
            continue
        out.append((start, line.removeprefix("$ "), []))
    return out


def examples() -> list[Example]:
    found = []
    for doc in DOCS:
        text = (ROOT / doc).read_text()
        for block in re.finditer(r"```(bash|console)\n(.*?)```", text, re.S):
            first = text[:block.start()].count("\n") + 2
            for line, command, shown in _commands(block.group(2)):
                for part in command.split("&&"):
                    part = re.sub(r"\s+#.*$", "", part.strip())  # a trailing comment
                    if not part.startswith("hydrosph ") or _synopsis(part):
                        continue
                    found.append(Example(doc, first + line, shlex.split(part)[1:],
                                         shown if block.group(1) == "console" else [],
                                         block.group(1) == "console"))
    return found


def _synopsis(command: str) -> bool:
    """A usage line, not an example: placeholders (CONFIG, ...) or alternatives (|)."""
    return "..." in command or "|" in command or bool(re.search(r"\b[A-Z]{3,}\b", command))


def _option(argv: list[str], *names: str) -> str | None:
    for k, a in enumerate(argv):
        if a in names and k + 1 < len(argv):
            return argv[k + 1]
    return None


def _config_args(argv: list[str]) -> list[str]:
    """The config and its options that validate takes (no -o, --overwrite, --resume, -q)."""
    out, skip = [], False
    for a in argv[1:]:
        if skip:
            skip = False
        elif a in ("-o", "--output"):
            skip = True
        elif a not in ("--overwrite", "--resume", "-q", "--quiet"):
            out.append(a)
    return out


class Runner:
    """Runs the examples of one doc in order, in a scratch folder, on real outputs."""

    def __init__(self, folder: Path, capsys, monkeypatch, examples: list[Example]):
        self.folder, self.capsys = folder, capsys
        monkeypatch.chdir(folder)
        (folder / "configs").symlink_to(ROOT / "configs")
        self.made: dict[str, list[str]] = {}   # output name -> the run command that makes it
        self.needs: dict[str, float] = {}      # output name -> the latest --times asked of it
        for ex in examples:
            times = _option(ex.argv, "--times")
            if ex.argv[0] == "plot" and times is not None:
                at = ex.argv.index("--times") + 1
                values = [float(v) for v in ex.argv[at:] if re.fullmatch(r"[0-9.e+-]+", v)]
                self.needs[ex.argv[1]] = max(self.needs.get(ex.argv[1], 0.0), *values)

    def call(self, argv: list[str]) -> tuple[int, str, str]:
        self.capsys.readouterr()
        code = main([self._path(a) for a in argv])
        out, err = self.capsys.readouterr()
        return code, out, err

    @staticmethod
    def _path(arg: str) -> str:
        return arg.replace("/tmp/", "./")   # the examples' /tmp files go to the scratch folder

    def check(self, ex: Example) -> tuple[int, str, str]:
        command = ex.argv[0]
        if command == "run":
            return self._run(ex)
        if command == "plan":
            return self.call([*ex.argv, "--no-compile"])
        if command == "study":
            return self._study(ex)
        for name in ex.argv[1:]:
            if name.endswith(".nc") and not Path(self._path(name)).exists() and name in self.made:
                self._stand_in(name)
        return self.call(ex.argv)

    def _run(self, ex: Example) -> tuple[int, str, str]:
        code, out, err = self.call(["validate", *_config_args(ex.argv)])
        target = _option(ex.argv, "-o", "--output")
        if target is not None:
            self.made[target] = ex.argv
        if code != 0 or _estimate(ex.argv).n * _estimate(ex.argv).steps >= QUICK:
            return code, out, err
        return self.call(ex.argv)

    def _stand_in(self, name: str) -> None:
        """The run that makes ``name``, coarsened for the examples that read it: dx and a fixed
        dt both k times larger (the same fraction of the stability limit) so that it has at
        most STAND_IN_PARTICLES particles, to the latest time those examples ask for (their
        ``--times``), at least STAND_IN_STEPS steps."""
        argv = [a for a in self.made[name] if a != "--resume"]
        est = _estimate(argv)
        k = max(1.0, (est.n / STAND_IN_PARTICLES) ** 0.5)
        dt = est.dt * k
        t_end = max(self.needs.get(name, 0.0), STAND_IN_STEPS * dt)
        coarse = ["--set", f"dx={est.dx * k!r}", "--unsafe-dx"]
        if est.dt_fixed:
            coarse += ["--set", f"time.dt={dt!r}"]
        code, _, err = self.call([*argv, "--overwrite", "-q", *coarse,
                                  "--set", f"time.t_end={t_end!r}",
                                  "--set", f"output.every={t_end / 8!r}",
                                  "--set", f"output.probe_every={t_end / 40!r}"])
        assert code == 0, f"the stand-in run for {name} failed: {err}"

    def _study(self, ex: Example) -> tuple[int, str, str]:
        from hydrosph.pluginmanager import default_registry
        from hydrosph.studies.study import load_study
        from hydrosph.studies.studyrun import check_variants

        spec = ex.argv[1]
        check_variants(load_study(spec, sets=[], registry=default_registry()[1]))
        argv = [a for a in ex.argv if a != "--plot"]
        return self.call([*argv, "--dry-run"])


def _estimate(argv: list[str]):
    """The preflight's estimate of a run example (particles, steps, dt)."""
    from hydrosph.cli import build_parser
    from hydrosph.config import load_config
    from hydrosph.pluginmanager import default_registry
    from hydrosph.runs.preflight import preflight

    args = build_parser().parse_args(["validate", *_config_args(argv)])
    reg = default_registry()[1]
    cfg = load_config(args.config, overrides=args.set, registry=reg)
    return preflight(cfg, reg, unsafe_dt=args.unsafe_dt, unsafe_dx=args.unsafe_dx)


def _by_doc():
    out = {}
    for ex in examples():
        out.setdefault(ex.doc, []).append(ex)
    return out


def test_the_docs_have_examples_to_check():
    found = _by_doc()
    assert len(found["README.md"]) >= 15 and len(found["docs/user-guide.md"]) >= 25
    commands = {ex.argv[0] for exs in found.values() for ex in exs}
    assert commands >= {"run", "plan", "validate", "compare", "export", "plot", "status", "study"}


@pytest.mark.slow
@pytest.mark.parametrize("doc", DOCS)
def test_every_example_of_the_doc_runs_as_it_says(doc, tmp_path, capsys, monkeypatch):
    runner = Runner(tmp_path, capsys, monkeypatch, _by_doc()[doc])
    problems = []
    for ex in _by_doc()[doc]:
        code, out, err = runner.check(ex)
        printed = out + err
        if code != ex.expected_exit:
            problems.append(f"{ex.id}: exit {code}, the doc implies {ex.expected_exit}: "
                            f"{printed.strip()[-400:]}")
            continue
        for shown in ex.shown:
            if shown.startswith(("error:", "run failed")) and shown[:70] not in printed:
                problems.append(f"{ex.id}: the doc shows {shown[:70]!r}; the code prints "
                                f"{printed.strip()[:300]!r}")
        if ex.shown and ex.argv[0] in ("validate", "plan") and code == 0:
            first = next(line for line in out.splitlines() if line.strip())
            if first.strip() != ex.shown[0].strip():
                problems.append(f"{ex.id}: the doc shows {ex.shown[0]!r} first, the code "
                                f"prints {first!r}")
    assert not problems, "\n".join(problems)


def _config_presets() -> list[tuple[Path, list[str]]]:
    """The option sets the configs' own comments suggest ("Quick preset: --set dx=...")."""
    found = []
    for path in sorted((ROOT / "configs").rglob("*.yaml")):
        comments = " ".join(line.lstrip("# ").rstrip() for line in path.read_text().splitlines()
                            if line.startswith("#"))
        for m in re.finditer(r"(?:--set \S+\s*)+(?:--unsafe-dx)?", comments):
            args = shlex.split(m.group(0).rstrip(" .,;)"))
            found.append((path, [a.rstrip(".,;)") for a in args]))
    return found


def test_every_preset_a_config_suggests_is_valid(capsys):
    """A preset a config's comment suggests passes the preflight (issue 20: the gate
    ablation's quick look suggested a dx that leaves the gate 2.99 particles thick)."""
    from hydrosph.pluginmanager import default_registry
    from hydrosph.studies.study import load_study
    from hydrosph.studies.studyrun import check_variants

    presets = _config_presets()
    assert len(presets) >= 7
    problems = []
    for path, args in presets:
        if path.parent.name == "studies":
            sets = [a for a in args if a not in ("--set", "--unsafe-dx")]
            try:
                check_variants(load_study(path, sets=sets, registry=default_registry()[1]))
            except Exception as exc:  # noqa: BLE001 - reported below
                problems.append(f"{path.name} {' '.join(args)}: {exc}")
        elif main(["validate", str(path), *args]) != 0:
            problems.append(f"{path.name} {' '.join(args)}: {capsys.readouterr().err.strip()}")
    assert not problems, "\n".join(problems)
