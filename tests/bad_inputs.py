"""The bad-input corpus (issue 17): every entry is a command line that must be
refused with exit code 2, one line on stderr holding ``fragment``, and nothing
written. Shared by ``tests/test_bad_inputs.py`` (in process, against this
checkout) and ``tools/bad_input_corpus.py`` (subprocesses with a timeout,
against any checkout: it counts clean refusals, tracebacks, hangs and silent
misreads).

An entry's ``argv`` may use ``{tmp}`` (its own empty folder, also the working
directory), ``{case}`` (``tmp/case.yaml``, written from ``case`` text when
given), ``{seed}``, ``{dec}``, ``{traj}``, ``{summary}`` and ``{cases}``.
``misread=True`` marks inputs that an old parser accepted as a wrong value:
exit 0 there is a silent misread. ``setup`` names a special file to make
(``fifo``, ``unreadable``); ``fault`` is Python run before ``main`` (in
process: a permission error from the OS).
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SEED = ROOT / "cases" / "seed001" / "acer_palmatum_printed.yaml"
DEC = ROOT / "cases" / "decelerator" / "test6.yaml"
AIRPLANE = ROOT / "cases" / "spinning_airplane" / "model_a_tail3.yaml"
DROP = ROOT / "cases" / "samara_drop" / "acer_palmatum.yaml"
TRAJ = ROOT / "cases" / "seed002" / "rabault_double_wing_seed_drop_example_trajectory.csv"
SUMMARY = ROOT / "cases" / "seed002" / "rabault_double_wing_seed_drops_summary.csv"
SEED_TEXT = SEED.read_text(encoding="utf-8")
UNWRITABLE = "/sys/samara_out"          # EACCES even for root


@dataclass
class Entry:
    id: str
    argv: list
    fragment: str
    case: str | bytes | None = None      # written to {tmp}/case.yaml
    files: dict = field(default_factory=dict)   # more files: name -> text or bytes
    misread: bool = False
    setup: str = ""
    fault: str = ""
    code: int = 2
    timeout: float = 60.0
    links: dict = field(default_factory=dict)   # name -> target: a symbolic link, or "hard:" + target


def seed_with(pattern: str, repl: str, count: int = 1) -> str:
    """The printed seed's case text with one substitution (a regular expression)."""
    text, n = re.subn(pattern, repl, SEED_TEXT, count=count)
    assert n, pattern
    return text


def mass(value: str) -> str:
    return seed_with(r"value: 0\.35 g,", f"value: {value},")


def numerics(extra: str) -> str:
    return seed_with(r"numerics:\n  method: auto\n", f"numerics:\n  method: auto\n{extra}")


E = Entry
SOLVE = ["solve", "{case}"]
SHOW = ["show", "{case}"]
GRID = ["--grid", "mass=0.3 g:0.4 g:3"]
CORPUS: list[Entry] = []

# ---------------------------------------------------------------- values silently misread
CORPUS += [
    E("latin1-microgram", SHOW, "not UTF-8", case=mass("350 µg").encode("latin-1"), misread=True),
    E("cp1252-file", SHOW, "not UTF-8", case=(SEED_TEXT.replace("title:", "title: café ·")).encode("cp1252"),
      misread=True),
    E("utf16-file", SHOW, "not UTF-8", case=SEED_TEXT.encode("utf-16")),
    E("zero-width-space", SHOW, "U+200B", case=mass('"3\u200b50 mg"'), misread=True),
    E("zero-width-joiner", SHOW, "U+200D", case=mass('"0.3\u200d5 g"'), misread=True),
    E("bom-inside-value", SHOW, "U+FEFF", case=mass('"0.35\ufeff g"'), misread=True),
    E("two-numbers", SHOW, "a second number", case=mass('"0.35 0.4 g"'), misread=True),
    E("two-numbers-int", SHOW, "a second number", case=mass('"3 50 mg"'), misread=True),
    E("number-after-unit", SHOW, "a second number", case=mass('"0.35 g 2"'), misread=True),
    E("bare-unit", SHOW, "no number", case=mass("g"), misread=True),
    E("bare-unit-compound", SHOW, "no number", case=seed_with(r"value: 1\.225 kg/m\^3", "value: kg/m^3"),
      misread=True),
    E("duplicate-key", SHOW, "given twice (lines", misread=True,
      case=seed_with(r"parameters:\n", "parameters:\n  mass: {value: 0.5 g, source: first}\n")),
    E("duplicate-top-key", SHOW, "given twice (lines", misread=True, case=SEED_TEXT + "\ntitle: again\n"),
    E("duplicate-leaf-key", SHOW, "given twice", misread=True, case=mass("0.35 g, value: 0.5 g")),
    E("yaml11-hex", SHOW, "edge_correction", misread=True,
      case=seed_with(r"value: 1\.125,", "value: 0x10,")),
    E("yaml11-sexagesimal", SHOW, "edge_correction", misread=True,
      case=seed_with(r"value: 1\.125,", "value: 1:30,")),
    E("max-iterations-fraction", SHOW, "numerics.max_iterations", misread=True,
      case=numerics("  max_iterations: 2.5\n")),
    E("set-zero-width", ["show", str(SEED), "--set", "mass=3\u200b50 mg"], "U+200B", misread=True),
    E("set-two-numbers", ["show", str(SEED), "--set", "mass=0.35 0.4 g"], "a second number", misread=True),
    E("set-bare-unit", ["show", str(SEED), "--set", "mass=g"], "no number", misread=True),
    E("set-twice", ["show", str(SEED), "--set", "mass=0.3 g", "--set", "mass=0.4 g"], "given twice", misread=True),
    E("kinematics-mass-two-numbers", ["kinematics", "{traj}", "--mass", "0.4 0.1 g"], "a second number",
      misread=True),
    E("kinematics-mass-bare-unit", ["kinematics", "{traj}", "--mass", "g"], "no number", misread=True),
    E("continue-to-two-numbers", ["continue", str(SEED), "--param", "mass", "--to", "0.4 0.5 g"],
      "a second number", misread=True),
]

# ---------------------------------------------------------------- non-roots reported as converged
CORPUS += [
    E("tol-1e3", ["solve", str(SEED), "--tol", "1e3"], "--tol", misread=True),
    E("tol-inf", ["solve", str(SEED), "--tol", "inf"], "--tol", misread=True),
    E("tol-0.5", ["solve", str(SEED), "--tol", "0.5"], "--tol", misread=True),
    E("tol-0.01", ["solve", str(SEED), "--tol", "0.01"], "--tol", misread=True),
    E("tol-nan", ["solve", str(SEED), "--tol", "nan"], "--tol"),
    E("tol-zero", ["solve", str(SEED), "--tol", "0"], "--tol"),
    E("tol-negative", ["solve", str(SEED), "--tol=-1e-8"], "--tol"),
    E("case-tolerance-inf", SOLVE, "numerics.tolerance", case=numerics("  tolerance: .inf\n"), misread=True),
    E("case-tolerance-1e300", SOLVE, "numerics.tolerance", case=numerics("  tolerance: 1e300\n"), misread=True),
    E("case-tolerance-0.5", SOLVE, "numerics.tolerance", case=numerics("  tolerance: 0.5\n"), misread=True),
    E("case-tolerance-text", SOLVE, "numerics.tolerance", case=numerics("  tolerance: loose\n")),
    E("case-tolerance-nan", SOLVE, "numerics.tolerance", case=numerics("  tolerance: .nan\n")),
    E("sweep-tol-1e3", ["sweep", str(SEED), *GRID, "--out", "{tmp}/s.parquet", "--tol", "1e3", "--no-progress"],
      "--tol", misread=True),
    E("case-max-iterations-huge", SOLVE, "numerics.max_iterations", case=numerics("  max_iterations: 1e12\n")),
    E("case-max-iterations-zero", SOLVE, "numerics.max_iterations", case=numerics("  max_iterations: 0\n")),
]

# ---------------------------------------------------------------- case files that are not files
CORPUS += [
    E("case-missing", ["show", "{tmp}/nope.yaml"], "no such file"),
    E("case-directory", ["show", "{tmp}"], "not a directory"),
    E("case-dev-zero", ["show", "/dev/zero"], "not a device", timeout=30),
    E("case-fifo", ["show", "{tmp}/fifo.yaml"], "FIFO", setup="fifo", timeout=20),
    E("case-permission-denied", ["show", "{tmp}/locked.yaml"], "permission denied", setup="unreadable",
      files={"locked.yaml": SEED_TEXT},
      fault="permission"),
    E("case-empty", SHOW, "empty", case=""),
    E("case-comments-only", SHOW, "holds no data", case="# nothing\n"),
    E("case-binary", SHOW, "not UTF-8", case=bytes(range(256)) * 4),
    E("case-list", SHOW, "mapping", case="- a\n- b\n"),
    E("case-scalar", SHOW, "mapping", case="just text\n"),
    E("case-tab-indent", SHOW, "valid YAML", case="model: samara_seed\nparameters:\n\tmass: 1\n"),
    E("case-unclosed", SHOW, "valid YAML", case="model: samara_seed\nparameters: {mass: {value: 1\n"),
    E("case-alias-bomb", SHOW, "after expanding aliases", timeout=60,
      case=SEED_TEXT + "\ndescription: &a0 [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
          f"z{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]\n" for i in range(1, 9)) + "w: [*a8, *a8, *a8]\n"),
    E("case-deep-nesting", SHOW, "levels of nesting", case="model: samara_seed\ntitle: " + "[" * 100000 + "]" * 100000),
    E("case-deep-mapping", SHOW, "levels of nesting",
      case="model: samara_seed\ntitle: " + "{a: " * 2000 + "1" + "}" * 2000 + "\n"),
    E("case-recursive-alias", SHOW, "recursive", case=SEED_TEXT + "\ndescription: &r [*r]\n"),
    E("case-too-large", SHOW, "at most", case=SEED_TEXT + "#" * 1_100_000 + "\n"),
]

# ---------------------------------------------------------------- values, keys and structure
CORPUS += [
    E("unit-200k-chars", SHOW, "at most 100 characters", case=mass('"0.35 ' + "g*" * 100000 + 'g"'), timeout=60),
    E("unit-8k-chars", SHOW, "at most 100 characters", case=mass('"0.35 ' + "g/" * 4000 + 'g"'), timeout=60),
    E("power-tower", SHOW, "NAME^N", case=mass('"9**9**9 g"'), timeout=30),
    E("power-tower-unit", SHOW, "mass", case=mass('"1 g**9**9**9"'), timeout=30),
    E("set-power-tower", ["show", str(SEED), "--set", "mass=9**9**9 g"], "NAME^N", timeout=30),
    E("huge-exponent", SHOW, "finite", case=mass("1e999 g")),
    E("nan-value", SHOW, "finite", case=mass("nan g")),
    E("inf-value", SHOW, "finite", case=mass("inf g")),
    E("negative-mass", SHOW, "unphysical", case=mass("-0.35 g")),
    E("zero-mass", SHOW, "unphysical", case=mass("0 g")),
    E("wrong-dimension", SHOW, "mass", case=mass("0.35 m")),
    E("squared-unit", SHOW, "mass", case=mass("0.35 g g")),
    E("unknown-unit", SHOW, "known unit", case=mass("0.35 gramz")),
    E("comma-decimal", SHOW, "mass", case=mass('"0,35 g"')),
    E("semicolon", SHOW, "mass", case=mass('"0.35 g;"')),
    E("greater-than", SHOW, "mass", case=mass('"> 0.35 g"')),
    E("expression-value", SHOW, "mass", case=mass('"0.3 + 0.05 g"')),
    E("bare-number-mass", SHOW, "bare number", case=mass("0.35")),
    E("bool-value", SHOW, "mass", case=mass("true")),
    E("null-value", SHOW, "mass", case=mass("null")),
    E("list-value", SHOW, "mass", case=mass("[0.35 g]")),
    E("angle-without-unit", SHOW, "pitch_angle", case=seed_with(r"value: -7 deg", "value: -7")),
    E("angle-as-length", SHOW, "angle", case=seed_with(r"value: -7 deg", "value: -7 m")),
    E("exponent-without-digits", SHOW, "exponent", case=mass('"3e g"')),
    E("unicode-minus", SHOW, "U+2212", misread=True,        # pint read it as +7 deg
      case=seed_with(r"value: -7 deg", 'value: "\u22127 deg"')),
    E("unknown-top-key", SHOW, "one of the case keys", case=SEED_TEXT + "\nextra: 1\n"),
    E("model-missing", SHOW, "model", case=re.sub(r"model: samara_seed\n", "", SEED_TEXT)),
    E("model-unknown", SHOW, "model", case=SEED_TEXT.replace("model: samara_seed", "model: nosuch")),
    E("model-number", SHOW, "model", case=SEED_TEXT.replace("model: samara_seed", "model: 3")),
    E("parameters-list", SHOW, "parameters", case=seed_with(r"parameters:\n(  .*\n)+?initial_guess:",
                                                             "parameters: [1, 2]\ninitial_guess:")),
    E("parameter-bare", SHOW, "bare", case=seed_with(r"  mass: .*\n", "  mass: 0.35 g\n")),
    E("parameter-no-source", SHOW, "exactly one of", case=seed_with(r"  mass: .*\n", "  mass: {value: 0.35 g}\n")),
    E("parameter-two-provenances", SHOW, "exactly one of",
      case=seed_with(r"  mass: .*\n", "  mass: {value: 0.35 g, source: a, assumed: b}\n")),
    E("parameter-empty-source", SHOW, "non-empty",
      case=seed_with(r"  mass: .*\n", "  mass: {value: 0.35 g, source: \"\"}\n")),
    E("parameter-unknown-leaf-key", SHOW, "mass.unit",
      case=seed_with(r"  mass: .*\n", "  mass: {value: 0.35 g, source: a, unit: g}\n")),
    E("parameter-unknown", SHOW, "parameters.nosuch",
      case=seed_with(r"parameters:\n", "parameters:\n  nosuch: {value: 1, source: a}\n")),
    E("parameter-missing", SHOW, "the key is missing", case=seed_with(r"  mass: .*\n", "")),
    E("range-one-value", SHOW, "range",
      case=seed_with(r"  mass: .*\n", "  mass: {value: 0.35 g, assumed: a, range: [0.3 g]}\n")),
    E("range-reversed", SHOW, "low < high",
      case=seed_with(r"  mass: .*\n", "  mass: {value: 0.35 g, assumed: a, range: [0.4 g, 0.3 g]}\n")),
    E("range-with-source", SHOW, "only beside",
      case=seed_with(r"  mass: .*\n", "  mass: {value: 0.35 g, source: a, range: [0.3 g, 0.4 g]}\n")),
    E("sd-negative", SHOW, "positive standard deviation",
      case=seed_with(r"  mass: .*\n", "  mass: {value: 0.35 g, assumed: a, sd: -0.01 g}\n")),
    E("sd-two-numbers", SHOW, "a second number", misread=True,
      case=seed_with(r"  mass: .*\n", "  mass: {value: 0.35 g, assumed: a, sd: \"0.01 0.02 g\"}\n")),
    E("option-unknown", SHOW, "options.nosuch", case=seed_with(r"options:\n", "options:\n  nosuch: 1\n")),
    E("option-bad-choice", SHOW, "formulation", case=SEED_TEXT.replace("formulation: printed", "formulation: x")),
    E("numerics-unknown", SHOW, "numerics.speed", case=numerics("  speed: fast\n")),
    E("numerics-bad-method", SHOW, "numerics.method", case=SEED_TEXT.replace("method: auto", "method: magic")),
    E("numerics-inner-outer-seed", SOLVE, "inner", case=SEED_TEXT.replace("method: auto", "method: inner_outer")),
    E("reference-unknown-output", SHOW, "reference.report.values.nosuch",
      case=SEED_TEXT.replace("sink_rate_m_s: 1.402", "nosuch: 1.402")),
    E("reference-text-value", SHOW, "a number in the unit",
      case=SEED_TEXT.replace("sink_rate_m_s: 1.402", "sink_rate_m_s: fast")),
    E("initial-guess-unknown", SHOW, "initial_guess.nosuch",
      case=seed_with(r"initial_guess:\n", "initial_guess:\n  nosuch: {value: 1, source: a}\n")),
    E("initial-guess-bad-unit", SHOW, "descent_velocity",
      case=SEED_TEXT.replace("{value: 1 m/s,", "{value: 1 kg,")),
    E("mesh-strips-100000", ["show", str(DEC), "--set", "mesh.strips=100000"], "mesh.strips"),
    E("mesh-chord-nodes-1e6", ["show", str(DEC), "--set", "mesh.chord_nodes=1000000"], "mesh.chord_nodes"),
    E("mesh-strips-fraction", ["show", str(DEC), "--set", "mesh.strips=2.5"], "integer"),
    E("set-unknown", ["show", str(SEED), "--set", "nosuch=1"], "nosuch"),
    E("set-no-equals", ["show", str(SEED), "--set", "mass"], "NAME=VALUE"),
    E("set-option-bad", ["show", str(SEED), "--set", "formulation=magic"], "formulation"),
]

# ---------------------------------------------------------------- methods and options of commands
CORPUS += [
    E("solve-inner-outer-seed", ["solve", str(SEED), "--method", "inner_outer"], "--method"),
    E("plot-inner-outer-seed", ["plot", str(SEED), "--method", "inner_outer", "--out", "{tmp}/p.png"], "--method"),
    E("sweep-inner-outer-seed", ["sweep", str(SEED), *GRID, "--out", "{tmp}/s.parquet", "--method", "inner_outer",
                                 "--no-progress"], "--method"),
    E("validate-inner-outer-seed", ["validate", str(SEED), "--method", "inner_outer"], "--method"),
    E("continue-outputs-nosuch", ["continue", str(SEED), "--param", "mass", "--to", "0.4 g", "--outputs", "nosuch"],
      "--outputs"),
    E("roots-outputs-nosuch", ["roots", str(SEED), "--outputs", "nosuch"], "--outputs"),
    E("continue-to-negative", ["continue", str(SEED), "--param", "mass", "--to", "-1 g"], "unphysical",
      misread=True),
    E("continue-to-zero", ["continue", str(SEED), "--param", "mass", "--to", "0 g"], "unphysical"),
    E("continue-to-bad-unit", ["continue", str(SEED), "--param", "mass", "--to", "1 m"], "mass"),
    E("continue-from-negative", ["continue", str(SEED), "--param", "mass", "--to", "0.4 g", "--from", "-1 g"],
      "--from"),
    E("continue-param-nosuch", ["continue", str(SEED), "--param", "nosuch", "--to", "1"], "nosuch"),
    E("continue-max-steps-zero", ["continue", str(SEED), "--param", "mass", "--to", "0.4 g", "--max-steps", "0"],
      "--max-steps"),
    E("continue-max-steps-negative", ["continue", str(SEED), "--param", "mass", "--to", "0.4 g",
                                      "--max-steps=-5"], "--max-steps"),
    E("continue-max-steps-huge", ["continue", str(SEED), "--param", "mass", "--to", "0.4 g", "--max-steps",
                                  "1000000000"], "--max-steps"),
    E("continue-max-steps-text", ["continue", str(SEED), "--param", "mass", "--to", "0.4 g", "--max-steps", "many"],
      "--max-steps"),
    E("continue-ds-zero", ["continue", str(SEED), "--param", "mass", "--to", "0.4 g", "--ds", "0"], "--ds"),
    E("continue-ds-negative", ["continue", str(SEED), "--param", "mass", "--to", "0.4 g", "--ds=-0.1"], "--ds"),
    E("continue-ds-text", ["continue", str(SEED), "--param", "mass", "--to", "0.4 g", "--ds", "small"], "--ds"),
    E("continue-ds-nan", ["continue", str(SEED), "--param", "mass", "--to", "0.4 g", "--ds", "nan"], "--ds"),
    E("continue-ds-whole-range-twice", ["continue", str(SEED), "--param", "mass", "--to", "0.4 g", "--ds", "2"],
      "--ds"),
    E("continue-ds-over-ds-max", ["continue", str(SEED), "--param", "mass", "--to", "0.4 g", "--ds", "0.5",
                                  "--ds-max", "0.2"], "--ds-max"),
    E("continue-ds-max-inf", ["continue", str(SEED), "--param", "mass", "--to", "0.4 g", "--ds-max", "inf"],
      "--ds-max"),
    E("continue-ds-max-with-unit", ["continue", str(SEED), "--param", "mass", "--to", "0.4 g", "--ds-max",
                                    "0.1 g"], "--ds-max"),
    E("continue-direction-word", ["continue", str(SEED), "--param", "mass", "--to", "0.4 g", "--direction",
                                  "sideways"], "--direction"),
    E("continue-direction-number", ["continue", str(SEED), "--param", "mass", "--to", "0.4 g", "--direction",
                                    "2"], "--direction"),
    E("roots-max-zero", ["roots", str(SEED), "--max", "0"], "--max"),
    E("roots-max-negative", ["roots", str(SEED), "--max=-3"], "--max"),
    E("roots-max-huge", ["roots", str(SEED), "--max", "100000"], "--max"),
    E("roots-max-text", ["roots", str(SEED), "--max", "all"], "--max"),
    E("spin-range-reversed", ["spin", str(SEED), "--range", "120:2"], "--range"),
    E("spin-range-equal", ["spin", str(SEED), "--range", "5:5"], "--range"),
    E("spin-range-inf", ["spin", str(SEED), "--range", "2:inf"], "--range"),
    E("spin-range-nan", ["spin", str(SEED), "--range", "nan:5"], "--range"),
    E("spin-range-text", ["spin", str(SEED), "--range", "fast"], "--range"),
    E("spin-range-three", ["spin", str(SEED), "--range", "1:2:3"], "--range"),
    E("sweep-grid-1e9", ["sweep", str(SEED), "--grid", "mass=0.3 g:0.4 g:1000000000", "--out", "{tmp}/s.parquet",
                         "--no-progress"], "at most", timeout=60),
    E("sweep-grid-product", ["sweep", str(SEED), "--grid", "mass=0.3 g:0.4 g:100000", "--grid",
                             "span=30 mm:40 mm:100000", "--out", "{tmp}/s.parquet", "--no-progress"], "at most",
      timeout=60),
    E("sweep-samples-1e9", ["sweep", str(SEED), "--lhs", "mass=0.3 g:0.4 g", "--samples", "1000000000", "--out",
                            "{tmp}/s.parquet", "--no-progress"], "--samples", timeout=60),
    E("sweep-grid-nosuch", ["sweep", str(SEED), "--grid", "nosuch=1:2:3", "--out", "{tmp}/s.parquet"], "nosuch"),
    E("sweep-grid-option", ["sweep", str(SEED), "--grid", "formulation=1:2:3", "--out", "{tmp}/s.parquet"],
      "option"),
    E("sweep-grid-zero-points", ["sweep", str(SEED), "--grid", "mass=0.3 g:0.4 g:0", "--out", "{tmp}/s.parquet"],
      "whole number"),
    E("sweep-grid-two-numbers", ["sweep", str(SEED), "--grid", "mass=0.3 0.1 g:0.4 g:3", "--out",
                                 "{tmp}/s.parquet"], "a second number", misread=True),
    E("sweep-workers-zero", ["sweep", str(SEED), *GRID, "--out", "{tmp}/s.parquet", "--workers", "0"], "--workers"),
    E("sweep-workers-huge", ["sweep", str(SEED), *GRID, "--out", "{tmp}/s.parquet", "--workers", "100000"],
      "--workers"),
    E("sweep-batch-zero", ["sweep", str(SEED), *GRID, "--out", "{tmp}/s.parquet", "--batch", "0"], "--batch"),
    E("sweep-dask-local-zero", ["sweep", str(SEED), *GRID, "--out", "{tmp}/s.parquet", "--dask", "local:0",
                                "--no-progress"], "local:N"),
    E("sweep-dask-local-text", ["sweep", str(SEED), *GRID, "--out", "{tmp}/s.parquet", "--dask", "local:x",
                                "--no-progress"], "local:N"),
    E("sweep-grid-and-lhs", ["sweep", str(SEED), *GRID, "--lhs", "span=30 mm:40 mm", "--out", "{tmp}/s.parquet"],
      "not both"),
    E("sweep-no-axes", ["sweep", str(SEED), "--out", "{tmp}/s.parquet"], "at least one"),
    E("sweep-out-txt", ["sweep", str(SEED), *GRID, "--out", "{tmp}/s.txt"], ".csv or .parquet"),
    E("optimize-20000-terms", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                               "+".join(["mass"] * 20000)], "at most", timeout=60),
    E("optimize-constraint-20000-terms", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                                          "sink_rate_m_s", "--constraint", "*".join(["mass"] * 20000) + ">=0"],
      "at most", timeout=60),
    E("optimize-deep-parentheses", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                                    "(" * 150 + "sink_rate_m_s" + ")" * 150], "--minimize", timeout=60),
    E("optimize-chain-1000", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                              "-".join(["mass"] * 999)], "at most", timeout=60),
    E("optimize-design-nosuch", ["optimize", str(SEED), "--design", "nosuch=1:2", "--minimize", "sink_rate_m_s"],
      "nosuch"),
    E("optimize-design-reversed", ["optimize", str(SEED), "--design", "span=45 mm:30 mm", "--minimize",
                                   "sink_rate_m_s"], "LOW < HIGH"),
    E("optimize-objective-nosuch", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize", "nosuch"],
      "nosuch"),
    E("optimize-objective-call", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                                  "__import__('os')"], "--minimize"),
    E("optimize-constraint-bad", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                                  "sink_rate_m_s", "--constraint", "spin_rate_hz"], "EXPRESSION>=VALUE"),
    E("optimize-multistart-negative", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                                       "sink_rate_m_s", "--multistart=-1"], "--multistart"),
    E("fit-free-nosuch", ["fit", str(SEED), "--data", "{summary}", "--free", "nosuch"], "nosuch"),
    E("fit-data-missing", ["fit", str(SEED), "--data", "{tmp}/none.csv", "--free", "lift_slope_2d"], "no such"),
    E("fit-data-fifo", ["fit", str(SEED), "--data", "{tmp}/fifo.csv", "--free", "lift_slope_2d"], "special file",
      setup="fifo-csv", timeout=20),
    E("kinematics-missing", ["kinematics", "{tmp}/none.csv"], "none.csv"),
    E("kinematics-blades-zero", ["kinematics", "{traj}", "--blades", "0"], "--blades"),
    E("stats-missing", ["stats", "{tmp}/none.csv", "--response", "u", "--by", "mass_g"], "no such"),
    E("stats-bins-one", ["stats", "{summary}", "--response", "u", "--by", "mass_g", "--bins", "1"], "--bins"),
    E("validate-missing", ["validate", "{tmp}/nowhere"], "nowhere"),
    E("validate-empty-dir", ["validate", "{tmp}"], "a case file or a directory"),
    E("compile-missing", ["compile", "{tmp}/none.yaml"], "none.yaml"),
    E("compile-set-nosuch", ["compile", str(SEED), "--set", "nosuch=1"], "nosuch"),
    E("compile-too-large", ["compile", str(DEC), "--set", "mesh.strips=160", "--set", "mesh.chord_nodes=80"],
      "too long", timeout=120),
    E("sensitivity-outputs-nosuch", ["sensitivity", str(SEED), "--outputs", "nosuch"], "nosuch"),
    E("uncertainty-samples-negative", ["uncertainty", str(SEED), "--samples=-1"], "--samples"),
    E("uncertainty-workers-zero", ["uncertainty", str(SEED), "--workers", "0"], "--workers"),
    E("optimize-divide-by-zero", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                                  "sink_rate_m_s/(1-1)"], "divisor other than zero"),
    E("uncertainty-no-samples-to-table", ["uncertainty", str(SEED), "--samples", "0", "--samples-table",
                                          "{tmp}/u.csv"], "--samples-table", misread=True),
]

CORPUS += [
    E("coefficients-grid-1e9", ["coefficients", str(AIRPLANE), "--alpha", "30 deg:90 deg:1000000000", "--omega",
                                "0.3"], "at most", timeout=60),
    E("coefficients-grid-product", ["coefficients", str(AIRPLANE), "--alpha", "30 deg:90 deg:10000", "--omega",
                                    "-0.9:0.9:10000"], "at most", timeout=60),
    E("coefficients-alpha-two-numbers", ["coefficients", str(AIRPLANE), "--alpha", "60 30 deg", "--omega", "0.3"],
      "a second number", misread=True),
    E("coefficients-tol-seed-model", ["coefficients", str(SEED), "--alpha", "60 deg", "--omega", "0.3"],
      "rotary-balance"),
]

CORPUS += [
    E("simulate-n-out-huge", ["simulate", str(DROP), "--t-end", "1 s", "--n-out", "1000000000", "--out",
                              "{tmp}/d.parquet"], "--n-out", timeout=60),
    E("simulate-t-end-two-numbers", ["simulate", str(DROP), "--t-end", "1 2 s", "--out", "{tmp}/d.parquet"],
      "a second number", misread=True),
    E("simulate-seed-model", ["simulate", str(SEED), "--t-end", "1 s", "--out", "{tmp}/d.parquet"], "no dynamics"),
    E("simulate-out-txt", ["simulate", str(DROP), "--t-end", "1 s", "--out", "{tmp}/d.txt"], ".parquet"),
]

# ---------------------------------------------------------------- junk tables
CORPUS += [
    E("plot-junk-parquet", ["plot", "{tmp}/junk.parquet", "--out", "{tmp}/p.png"], "junk.parquet",
      files={"junk.parquet": b"PAR1 this is not parquet"}),
    E("plot-empty-csv", ["plot", "{tmp}/empty.csv", "--out", "{tmp}/p.png"], "empty.csv", files={"empty.csv": ""}),
    # round 2 of the audits: drawn, exit 0: empty panels, vertical lines, inf as a gap
    E("plot-x-all-empty", ["plot", "{tmp}/t.csv", "--out", "{tmp}/p.png"], "at least two different values",
      files={"t.csv": "t_s,sink_rate_m_s\n,1\n,2\n,3\n"}, misread=True),
    E("plot-x-constant", ["plot", "{tmp}/t.csv", "--out", "{tmp}/p.png"], "at least two different values",
      files={"t.csv": "t_s,sink_rate_m_s\n1,1\n1,2\n1,3\n"}, misread=True),
    E("plot-numbers-without-units", ["plot", "{tmp}/t.csv", "--out", "{tmp}/p.png"], "these vary but carry none: bar",
      files={"t.csv": "foo,bar\n1,2\n2,5\n3,4\n"}),      # was "no numeric column that varies"
    E("plot-inf-cell", ["plot", "{tmp}/t.csv", "--out", "{tmp}/p.png"], "not inf",
      files={"t.csv": "t_s,sink_rate_m_s\n1,1\n2,inf\n3,3\n"}, misread=True),
    E("plot-csv-no-columns", ["plot", "{tmp}/t.csv", "--out", "{tmp}/p.png"], "t.csv",
      files={"t.csv": "a,b\n1,2\n"}),
    E("plot-csv-x-nosuch", ["plot", "{tmp}/t.csv", "--x", "nosuch", "--out", "{tmp}/p.png"], "nosuch",
      files={"t.csv": "mass,sink_rate_m_s\n1,2\n"}),
    E("plot-missing-table", ["plot", "{tmp}/none.parquet"], "no such"),
    E("stats-junk-parquet", ["stats", "{tmp}/junk.parquet", "--response", "u", "--by", "mass_g"], "junk.parquet",
      files={"junk.parquet": b"PAR1 junk"}),
    E("fit-junk-parquet", ["fit", str(SEED), "--data", "{tmp}/junk.parquet", "--free", "lift_slope_2d"],
      "junk.parquet", files={"junk.parquet": b"PAR1 junk"}),
    E("kinematics-junk-csv", ["kinematics", "{tmp}/junk.csv", "--mass", "0.4 g"], "junk.csv",
      files={"junk.csv": "\x00\x01\x02 not a table\n,,,\n"}),
]

# ---------------------------------------------------------------- output paths: directory, missing folder, unwritable
_OUTPUTS = [
    ("solve-table", ["solve", str(SEED), "--table"], ".csv", "--table"),
    ("solve-nodes", ["solve", str(DEC), "--nodes"], ".csv", "--nodes"),
    ("sweep-out", ["sweep", str(SEED), *GRID, "--no-progress", "--out"], ".parquet", "--out"),
    ("continue-out", ["continue", str(SEED), "--param", "mass", "--to", "0.36 g", "--out"], ".csv", "--out"),
    ("spin-out", ["spin", str(SEED), "--range", "20:40 rad/s", "--out"], ".csv", "--out"),
    ("validate-out", ["validate", str(SEED), "--out"], ".json", "--out"),
    ("plot-case-out", ["plot", str(SEED), "--out"], ".png", "--out"),
    ("plot-table-out", ["plot", "{tmp}/b.csv", "--out"], ".png", "--out"),
    ("kinematics-out", ["kinematics", "{traj}", "--mass", "2.16 g", "--out"], ".csv", "--out"),
    ("kinematics-series", ["kinematics", "{traj}", "--mass", "2.16 g", "--series"], ".csv", "--series"),
    ("stats-out", ["stats", "{summary}", "--response", "u", "--by", "mass_g", "--out"], ".csv", "--out"),
    ("uncertainty-samples-table", ["uncertainty", str(SEED), "--samples", "4", "--samples-table"], ".csv",
     "--samples-table"),
    ("coefficients-out", ["coefficients", str(AIRPLANE), "--alpha", "60 deg", "--omega", "0.3", "--out"], ".csv",
     "--out"),
    ("simulate-out", ["simulate", str(DROP), "--t-end", "0.05 s", "--n-out", "5", "--out"], ".csv", "--out"),
    ("track-out", ["track", "--front", "{tmp}/frames", "--bottom", "{tmp}/frames", "--fps", "1500", "--scale",
                   "0.1 mm", "--out"], ".csv", "--out"),
]
_BRANCHES = "parameter,mass,sink_rate_m_s\nmass,0.0003,1.3\nmass,0.00031,1.31\n"
for name, argv, suffix, flag in _OUTPUTS:
    files = {"b.csv": _BRANCHES} if "{tmp}/b.csv" in argv else {}
    CORPUS += [
        E(f"{name}-is-directory", argv + ["{tmp}/adir" + suffix], f"{flag}", files={**files, "adir" + suffix + "/x": ""}),
        E(f"{name}-missing-folder", argv + ["{tmp}/no/such/folder/out" + suffix], "does not exist", files=files),
        E(f"{name}-unwritable", argv + [UNWRITABLE + suffix], "writable", files=files),
        E(f"{name}-parent-is-file", argv + ["{tmp}/afile/out" + suffix], "not a folder",
          files={**files, "afile": "x"}),
    ]


# ---------------------------------------------------------------- issue 29: outputs that are inputs
TRAJ_TEXT = TRAJ.read_text(encoding="utf-8")
SUMMARY_TEXT = SUMMARY.read_text(encoding="utf-8")
_T = {"t.csv": TRAJ_TEXT}
CORPUS += [
    E("validate-out-is-case", ["validate", "{tmp}/c.yaml", "--out", "{tmp}/c.yaml"], "same file",
      files={"c.yaml": SEED_TEXT}, misread=True),
    E("validate-out-symlink-to-case", ["validate", "{tmp}/c.yaml", "--out", "{tmp}/v.json"], "same file",
      files={"c.yaml": SEED_TEXT}, links={"v.json": "c.yaml"}, misread=True),
    E("validate-out-hard-link-to-case", ["validate", "{tmp}/c.yaml", "--out", "{tmp}/v.json"], "same file",
      files={"c.yaml": SEED_TEXT}, links={"v.json": "hard:c.yaml"}, misread=True),
    E("validate-out-in-its-folder", ["validate", "{tmp}", "--out", "{tmp}/c.yaml"], "same file",
      files={"c.yaml": SEED_TEXT}, misread=True),
    E("validate-out-dotted-path", ["validate", "{tmp}/c.yaml", "--out", "{tmp}/./sub/../c.yaml"], "same file",
      files={"c.yaml": SEED_TEXT, "sub/x": ""}, misread=True),
    E("kinematics-out-is-input", ["kinematics", "{tmp}/t.csv", "--mass", "2.16 g", "--out", "{tmp}/t.csv"],
      "same file", files=_T, misread=True),
    E("kinematics-series-is-input", ["kinematics", "{tmp}/t.csv", "--mass", "2.16 g", "--series", "{tmp}/t.csv"],
      "same file", files=_T, misread=True),
    E("kinematics-out-is-series", ["kinematics", "{tmp}/t.csv", "--mass", "2.16 g", "--out", "{tmp}/o.csv",
                                   "--series", "{tmp}/o.csv"], "same file", files=_T),
    E("kinematics-out-in-glob", ["kinematics", "{tmp}/*.csv", "--mass", "2.16 g", "--out", "{tmp}/u.csv"],
      "same file", files={**_T, "u.csv": TRAJ_TEXT}, misread=True),
    E("kinematics-meta-is-out", ["kinematics", "{tmp}/t.csv", "--meta", "{tmp}/m.csv", "--out", "{tmp}/m.csv"],
      "same file", files={**_T, "m.csv": "file,mass_g\nt.csv,2.16\n"}, misread=True),
    E("stats-out-is-table", ["stats", "{tmp}/s.csv", "--response", "u", "--by", "mass_g", "--out", "{tmp}/s.csv"],
      "same file", files={"s.csv": SUMMARY_TEXT}, misread=True),
    E("spin-out-is-case", ["spin", "{tmp}/c.csv", "--range", "20:40 rad/s", "--out", "{tmp}/c.csv"], "same file",
      files={"c.csv": SEED_TEXT}),
    E("solve-table-is-case", ["solve", "{tmp}/c.yaml", "--table", "{tmp}/c.yaml"], "same file",
      files={"c.yaml": SEED_TEXT}),
    E("plot-out-is-table", ["plot", "{tmp}/b.csv", "--out", "{tmp}/b.csv"], "same file",
      files={"b.csv": "parameter,mass,sink_rate_m_s\nmass,0.0003,1.3\nmass,0.00031,1.31\n"}),
    E("sweep-out-is-case", ["sweep", "{tmp}/c.parquet", *GRID, "--out", "{tmp}/c.parquet", "--no-progress"],
      "same file", files={"c.parquet": SEED_TEXT}),
    E("fit-samples-table-is-data", ["uncertainty", "{tmp}/c.yaml", "--samples", "4", "--samples-table",
                                    "{tmp}/c.yaml"], "same file", files={"c.yaml": SEED_TEXT}),
]

# ---------------------------------------------------------------- issue 29: integrator tolerances, counts
_SIM = ["simulate", str(DROP), "--t-end", "1 s", "--out", "{tmp}/d.csv"]
CORPUS += [
    E("simulate-rtol-10-atol-10", _SIM + ["--rtol", "10", "--atol", "10"], "--rtol", misread=True),
    E("simulate-rtol-1e3", _SIM + ["--rtol", "1e3"], "--rtol", misread=True),
    E("simulate-atol-1", _SIM + ["--atol", "1"], "--atol", misread=True),
    E("simulate-rtol-0.01", _SIM + ["--rtol", "0.01"], "--rtol", misread=True),
    E("simulate-rtol-1e-300", _SIM + ["--rtol", "1e-300"], "--rtol"),
    E("simulate-rtol-nan", _SIM + ["--rtol", "nan"], "--rtol"),
    E("simulate-atol-inf", _SIM + ["--atol", "inf"], "--atol"),
    E("simulate-atol-negative", _SIM + ["--atol=-1e-8"], "--atol"),
    E("optimize-multistart-zero", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                                   "sink_rate_m_s", "--multistart", "0"], "--multistart", misread=True),
    E("optimize-multistart-huge", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                                   "sink_rate_m_s", "--multistart", "1000000000"], "--multistart"),
    E("optimize-seed-text", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                             "sink_rate_m_s", "--seed", "x"], "--seed"),
    # issue 26's new options
    E("optimize-fold-margin-text", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                                    "sink_rate_m_s", "--fold-margin", "wide"], "--fold-margin"),
    E("optimize-fold-margin-one", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                                   "sink_rate_m_s", "--fold-margin", "1"], "--fold-margin"),
    E("optimize-fold-margin-nan", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                                   "sink_rate_m_s", "--fold-margin", "nan"], "--fold-margin"),
    E("optimize-out-not-json", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                                "sink_rate_m_s", "--out", "{tmp}/r.parquet"], "--out"),
    E("optimize-history-txt", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                               "sink_rate_m_s", "--history", "{tmp}/h.txt"], "--history"),
    E("continue-fold-out-alone", ["continue", str(SEED), "--param", "mass", "--to", "0.36 g", "--fold-out",
                                  "{tmp}/f.csv"], "--fold-out"),
    E("continue-fold-in-same", ["continue", str(SEED), "--param", "mass", "--to", "0.36 g", "--fold-in",
                                "mass=0.3 g:0.4 g"], "--fold-in"),
    E("continue-fold-in-unknown", ["continue", str(SEED), "--param", "mass", "--to", "0.36 g", "--fold-in",
                                   "pitchx=1 deg:2 deg"], "--fold-in"),
    E("continue-fold-in-reversed", ["continue", str(SEED), "--param", "mass", "--to", "0.36 g", "--fold-in",
                                    "pitch_angle=2 deg:1 deg"], "--fold-in"),
    E("continue-fold-in-unitless", ["continue", str(SEED), "--param", "mass", "--to", "0.36 g", "--fold-in",
                                    "pitch_angle=1:2"], "--fold-in"),
    E("stats-bins-huge", ["stats", "{summary}", "--response", "u", "--by", "mass_g", "--bins", "1000000000"],
      "--bins"),
    E("out-name-with-newline", ["solve", str(SEED), "--table", "{tmp}/no\nsuch/x.csv"], "control characters"),
    E("case-name-with-escape", ["show", "{tmp}/\x1b[2Jx.yaml"], "control characters"),
    E("plot-case-with-x", ["plot", str(SEED), "--x", "nosuch", "--out", "{tmp}/p.png"], "--x", misread=True),
    E("plot-case-with-y-unit", ["plot", str(SEED), "--y-unit", "mN", "--out", "{tmp}/p.png"], "--y-unit",
      misread=True),
    E("plot-table-with-set", ["plot", "{tmp}/b.csv", "--set", "mass=1 g", "--out", "{tmp}/p.png"], "--set",
      files={"b.csv": "parameter,mass,sink_rate_m_s\nmass,0.0003,1.3\nmass,0.00031,1.31\n"}, misread=True),
    E("sweep-seed-with-grid", ["sweep", str(SEED), *GRID, "--out", "{tmp}/s.parquet", "--seed", "x"], "--seed",
      misread=True),
    E("sweep-seed-negative", ["sweep", str(SEED), "--lhs", "mass=0.3 g:0.4 g", "--samples", "2", "--seed=-1",
                              "--out", "{tmp}/s.parquet"], "--seed"),
    E("optimize-constant-objective", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize", "1e308"],
      "not a constant", misread=True),
    E("optimize-hex-number", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                              "sink_rate_m_s*0x10"], "plain decimal", misread=True),
    E("optimize-constant-constraint", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                                       "sink_rate_m_s", "--constraint", "2>=1"], "not a constant", misread=True),
    E("uncertainty-samples-1e20", ["uncertainty", str(SEED), "--samples", "99999999999999999999"], "--samples"),
    E("uncertainty-workers-huge", ["uncertainty", str(SEED), "--workers", "100000"], "--workers"),
    E("uncertainty-seed-2e32", ["uncertainty", str(SEED), "--seed", "4294967296"], "--seed"),
    E("sensitivity-top-zero", ["sensitivity", str(SEED), "--top", "0"], "--top"),
    E("tol-1e-320", ["solve", str(SEED), "--tol", "1e-320"], "at least 1e-15"),
    E("case-tolerance-1e-300", SOLVE, "numerics.tolerance", case=numerics("  tolerance: 1e-300\n")),
    E("coefficients-omega-1e20", ["coefficients", str(AIRPLANE), "--alpha", "60 deg", "--omega", "1e20"], "--omega",
      misread=True),
    E("coefficients-beta-100deg", ["coefficients", str(AIRPLANE), "--alpha", "60 deg", "--omega", "0.3", "--beta",
                                   "100 deg"], "--beta"),
    E("spin-range-bare-numbers", ["spin", str(SEED), "--range", "1:300"], "no unit", misread=True),
    E("spin-range-bare-low-unit-high", ["spin", str(SEED), "--range", "1 Hz:300"], "no unit"),
]

# ---------------------------------------------------------------- issue 29: encodings and characters
CORPUS += [
    E("case-nul", SHOW, "U+0000", case=SEED_TEXT.replace("title:", "title: a\x00b #", 1)),
    # round 2 of the audits: a "\r" in a title overwrote the printed line, a "\n" in a source forged a row of
    # show's table, U+202E reversed the text after it (all exit 0)
    E("title-with-cr-escape", SHOW, "U+000D", case=SEED_TEXT.replace("title:", 'title: "a\\rforged" #', 1),
      misread=True),
    E("source-with-newline-escape", SHOW, "U+000A", misread=True,
      case=SEED_TEXT.replace('"[samara-flex] Table 1; App. B mass = 0.00035"', '"a\\nspan 99 m forged"', 1)),
    E("title-with-bidi-override", SHOW, "U+202E", case=SEED_TEXT.replace("title:", "title: \u202eabc #", 1),
      misread=True),
    E("model-name-300k", SHOW, "characters)", case=SEED_TEXT.replace("model: samara_seed", "model: " + "m" * 300000, 1)),
    E("case-bel-in-comment", SHOW, "U+0007", case=SEED_TEXT + "# ring \x07\n"),
    E("case-esc-in-comment", SHOW, "U+001B", case=SEED_TEXT + "# \x1b[31mred\x1b[0m\n"),
    E("case-del", SHOW, "U+007F", case=SEED_TEXT.replace("title:", "title: a\x7fb #", 1)),
    E("case-c1-control", SHOW, "U+009B", case=SEED_TEXT + "# \x9b\n"),
    E("case-vertical-tab", SHOW, "U+000B", case=SEED_TEXT + "# \x0b\n"),
    E("fullwidth-digits", SHOW, "U+FF13", case=mass('"\uff13\uff15 mg"'), misread=True),
    E("arabic-indic-digits", SHOW, "U+0663", case=mass('"\u0663\u0665\u0660 mg"'), misread=True),
    E("devanagari-digits", SHOW, "U+0969", case=mass('"\u0969\u096b\u0966 mg"'), misread=True),
    E("fullwidth-exponent", SHOW, "U+FF12", case=mass('"3.5e-\uff12 g"'), misread=True),
    E("max-iterations-fullwidth", SHOW, "numerics.max_iterations", case=numerics('  max_iterations: "\uff11\uff12"\n'),
      misread=True),
    E("set-fullwidth", ["show", str(SEED), "--set", "mass=\uff10.35 g"], "U+FF10", misread=True),
    E("tol-fullwidth", ["solve", str(SEED), "--tol", "\uff11e-8"], "U+FF11", misread=True),
    E("max-steps-arabic-indic", ["continue", str(SEED), "--param", "mass", "--to", "0.36 g", "--max-steps",
                                 "\u0663"], "U+0663", misread=True),
    E("workers-devanagari", ["sweep", str(SEED), *GRID, "--out", "{tmp}/s.parquet", "--workers", "\u0968"],
      "U+0968", misread=True),
    E("rtol-fullwidth", _SIM + ["--rtol", "\uff11e-8"], "U+FF11", misread=True),
    E("integer-of-400-digits", SHOW, "finite", case=mass("1" + "0" * 400)),
    E("mass-1e308-g", SHOW, "magnitude", case=mass('"1e308 g"'), misread=True),
    E("mass-denormal", SHOW, "magnitude", case=mass('"1e-320 g"'), misread=True),
    E("set-span-1e40", ["show", str(SEED), "--set", "span=1e40 m"], "magnitude", misread=True),
    E("merge-key-gives-a-key-twice", SHOW, "merge keys", misread=True,
      case=SEED_TEXT.replace("parameters:\n", "parameters:\n  <<: {mass: {value: 1 g, source: a}}\n", 1)),
    E("title-not-text", SHOW, "title", case=SEED_TEXT.replace("title:", "title: [1, 2] #", 1)),
    E("note-not-text", SHOW, "mass.note", case=mass("0.35 g, note: [1]")),
    E("time-budget-bare", SOLVE, "numerics.time_budget", case=numerics("  time_budget: 5\n"), misread=True),
    E("time-budget-bare-mapping", SOLVE, "numerics.time_budget",
      case=numerics("  time_budget: {value: 5, assumed: a}\n"), misread=True),
    E("time-budget-1e-300-s", SOLVE, "numerics.time_budget", case=numerics("  time_budget: 1e-300 s\n")),
    E("time-budget-1e300-s", SOLVE, "numerics.time_budget", case=numerics("  time_budget: 1e300 s\n")),
    E("range-not-holding-value", SHOW, "outside", misread=True,
      case=seed_with(r"  mass: .*\n", "  mass: {value: 0.35 g, assumed: a, range: [0.4 g, 0.5 g]}\n")),
    E("assumed-without-range", SHOW, "range", misread=True,
      case=seed_with(r"  mass: .*\n", "  mass: {value: 0.35 g, assumed: a}\n")),
    E("initial-guess-assumed-without-range", SHOW, "range", misread=True,
      case=seed_with(r"descent_velocity: \{value: 1 m/s, +source: [^}]*\}", "descent_velocity: {value: 1 m/s, assumed: a}")),
]

# ---------------------------------------------------------------- issue 29: the drop pipeline
def _traj(rows, cols="t_s,z_m"):
    return cols + "\n" + "".join(rows)


_FALL = [f"{i / 30!r},{1 - 0.01 * i!r}\n" for i in range(40)]
def _png(width, height):
    """A PNG whose header claims width x height pixels (valid CRCs, a few bytes of data)."""
    import struct
    import zlib

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(b"\x00" * 16)) + chunk(b"IEND", b""))


_PNG_HUGE = _png(60000, 60000)
_TRACK = ["track", "--front", "{tmp}/frames", "--bottom", "{tmp}/frames", "--fps", "1500", "--scale", "0.1 mm",
          "--out", "{tmp}/o.csv"]
CORPUS += [
    E("kinematics-fifo", ["kinematics", "{tmp}/fifo.csv", "--mass", "1 g"], "FIFO", setup="fifo-csv", timeout=20),
    E("kinematics-meta-fifo", ["kinematics", "{traj}", "--meta", "{tmp}/fifo.csv"], "special file",
      setup="fifo-csv", timeout=20),
    E("stats-fifo", ["stats", "{tmp}/fifo.csv", "--response", "u", "--by", "mass_g"], "special file",
      setup="fifo-csv", timeout=20),
    E("track-fifo", ["track", "--front", "{tmp}/fifo.csv", "--bottom", "{tmp}/fifo.csv", "--fps", "1500",
                     "--scale", "0.1 mm", "--out", "{tmp}/o.csv"], "FIFO", setup="fifo-csv", timeout=20),
    E("track-frame-fifo", _TRACK, "FIFO", setup="fifo-frame", timeout=20),
    E("track-png-60000-squared", _TRACK, "pixels", files={"frames/a.png": _PNG_HUGE}),
    E("kinematics-rows-cap", ["kinematics", "{tmp}/r.csv", "--mass", "1 g"], "at most 200000 rows",
      files={"r.csv": "t_s,z_m\n" + "0,0\n" * 200_005}),
    E("kinematics-too-large", ["kinematics", "{tmp}/r.csv", "--mass", "1 g"], "bytes",
      files={"r.csv": "t_s,z_m\n" + "#" * 70_000_000 + "\n"}, timeout=60),
    E("stats-rows-cap", ["stats", "{tmp}/r.csv", "--response", "u", "--by", "mass_g"], "at most 200000 rows",
      files={"r.csv": "u_mean_m_s,mass_g\n" + "1,2\n" * 200_005}),
    E("kinematics-1e308", ["kinematics", "{tmp}/h.csv", "--mass", "1 g"], "positions of at most", misread=True,
      files={"h.csv": _traj(f"{i / 30!r},{1e308 - i * 1e300!r}\n" for i in range(40))}),
    E("kinematics-1e308-pixels", ["kinematics", "{tmp}/h.csv", "--mass", "1 g"], "positions of at most",
      misread=True, files={"h.csv": _traj((f"{i / 30!r},{1 - 0.01 * i!r},1e308\n" for i in range(40)),
                                          "t_s,z_m,x_px")}),
    E("kinematics-time-1e308", ["kinematics", "{tmp}/h.csv", "--mass", "1 g"], "times of at most",
      files={"h.csv": _traj(f"{i * 1e306!r},{1 - 0.01 * i!r}\n" for i in range(40))}),
    E("kinematics-rising", ["kinematics", "{tmp}/h.csv", "--mass", "1 g"], "rises", misread=True,
      files={"h.csv": _traj(f"{i / 30!r},{0.01 * i!r}\n" for i in range(40))}),
    E("kinematics-still", ["kinematics", "{tmp}/h.csv", "--mass", "1 g"], "a seed that falls", misread=True,
      files={"h.csv": _traj(f"{i / 30!r},1.0\n" for i in range(40))}),
    E("kinematics-still-depth", ["kinematics", "{tmp}/h.csv", "--mass", "1 g"], "a seed that falls", misread=True,
      files={"h.csv": _traj((f"{i / 30!r},{500 + 1e-4 * i!r}\n" for i in range(40)), "t_s,y_mm")}),
    E("kinematics-lost-flag-text", ["kinematics", "{tmp}/h.csv", "--mass", "1 g"], "0/1 flags", misread=True,
      files={"h.csv": _traj((f"{i / 30!r},{1 - 0.01 * i!r},maybe\n" for i in range(40)), "t_s,z_m,lost")}),
    E("kinematics-angle-1e308", ["kinematics", "{tmp}/h.csv", "--mass", "1 g"], "angles of at most", misread=True,
      files={"h.csv": _traj((f"{i / 30!r},{1 - 0.01 * i!r},1e308\n" for i in range(40)), "t_s,z_m,alpha_deg")}),
    E("kinematics-frame-fraction", ["kinematics", "{tmp}/h.csv", "--mass", "1 g", "--fps", "30"], "whole frame",
      files={"h.csv": _traj((f"{i + 0.5!r},{1 - 0.01 * i!r}\n" for i in range(40)), "frame,z_m")}),
    E("kinematics-blades-1000", ["kinematics", "{traj}", "--mass", "2.16 g", "--blades", "1000"], "--blades",
      misread=True),
    E("kinematics-blades-beyond-tips", ["kinematics", "{traj}", "--mass", "2.16 g", "--blades", "3"],
      "wing tips tracked", misread=True),
    E("kinematics-duplicate-columns", ["kinematics", "{tmp}/d.csv", "--mass", "1 g"], "given twice", misread=True,
      files={"d.csv": _traj((f"{i / 30!r},{1 - 0.01 * i!r},{1 - 0.02 * i!r}\n" for i in range(40)),
                            "t_s,z_m,z_m")}),
    E("stats-duplicate-columns", ["stats", "{tmp}/s.csv", "--response", "u", "--by", "mass_g"], "given twice",
      files={"s.csv": "u_mean_m_s,mass_g,mass_g\n1,2,3\n2,3,4\n"}),
    E("kinematics-meta-mass-1e308", ["kinematics", "{tmp}/t.csv", "--meta", "{tmp}/m.csv"], "m.csv: mass_g",
      files={**_T, "m.csv": "file,mass_g\nt.csv,1e308\n"}, misread=True),
    E("kinematics-meta-mass-text", ["kinematics", "{tmp}/t.csv", "--meta", "{tmp}/m.csv"], "mass_g",
      files={**_T, "m.csv": "file,mass_g\nt.csv,heavy\n"}),
    E("kinematics-mass-1e308", ["kinematics", "{traj}", "--mass", "1e300 g"], "--mass", misread=True),
    E("kinematics-scale-huge", ["kinematics", "{traj}", "--mass", "2.16 g", "--scale", "1 km"], "--scale"),
    E("kinematics-fps-huge", ["kinematics", "{traj}", "--mass", "2.16 g", "--fps", "1e300"], "--fps"),
    E("track-fps-1e308", _TRACK[:5] + ["1e308"] + _TRACK[6:], "--fps", files={"frames/a.png": _PNG_HUGE}),
]

# ---------------------------------------------------------------- issue 29: sweep and Dask error paths
_SW = ["sweep", str(SEED), *GRID, "--out", "{tmp}/s.parquet", "--no-progress"]
CORPUS += [
    E("sweep-resume-meta-not-json", _SW + ["--resume"], "damaged", files={"s.parquet.parts/meta.json": "{bad"}),
    E("sweep-resume-meta-binary", _SW + ["--resume"], "damaged",
      files={"s.parquet.parts/meta.json": bytes(range(256))}),
    E("sweep-resume-meta-list", _SW + ["--resume"], "journal", files={"s.parquet.parts/meta.json": "[1, 2]"}),
    E("sweep-resume-rows-directory", _SW + ["--resume"], "not a file",
      files={"s.parquet.parts/rows.jsonl/x": ""}),
    E("sweep-lock-is-directory", _SW, "lock", files={"s.parquet.lock/x": ""}),
    E("validate-lock-is-directory", ["validate", str(SEED), "--out", "{tmp}/v.json"], "lock",
      files={"v.json.lock/x": ""}),
    E("sweep-journal-is-a-link", _SW, "not a link", files={"target/precious": "keep"},
      links={"s.parquet.parts": "target"}),
    E("sweep-journal-is-a-file", _SW, "not a link", files={"s.parquet.parts": "x"}),
    E("sweep-tmp-is-a-link", _SW, "not a link", files={"c.yaml": SEED_TEXT}, links={"s.parquet.tmp": "c.yaml"}),
    E("validate-journal-is-a-link", ["validate", str(SEED), "--out", "{tmp}/v.json"], "not a link",
      files={"target/precious": "keep"}, links={"v.json.parts": "target"}),
    E("kinematics-journal-is-a-file", ["kinematics", "{traj}", "{traj}", "--mass", "2.16 g", "--out", "{tmp}/k.csv"],
      "not a link", files={"k.csv.parts": "x"}),
    E("sweep-dask-not-an-address", _SW + ["--dask", "not an address"], "--dask"),
    E("sweep-dask-no-port", _SW + ["--dask", "tcp://127.0.0.1"], "--dask"),
    E("sweep-dask-port-huge", _SW + ["--dask", "127.0.0.1:999999"], "--dask"),
    E("sweep-dashboard-without-dask", _SW + ["--dask-dashboard"], "--dask-dashboard"),
    E("sweep-dashboard-public", _SW + ["--dask", "local:1", "--dask-dashboard", "0.0.0.0:8787"],
      "--dask-dashboard"),
]


# ---------------------------------------------------------------- hostile2: a CSV output's metadata file F.csv.json
_DROP_TEXT = DROP.read_text(encoding="utf-8")
CORPUS += [
    E("simulate-metadata-is-case", ["simulate", "{tmp}/d.csv.json", "--t-end", "0.05 s", "--n-out", "5", "--out",
                                    "{tmp}/d.csv"], "metadata file", files={"d.csv.json": _DROP_TEXT}, misread=True),
    E("simulate-metadata-is-directory", ["simulate", str(DROP), "--t-end", "0.05 s", "--n-out", "5", "--out",
                                         "{tmp}/d.csv"], "metadata file", files={"d.csv.json/x": ""}),
    E("kinematics-metadata-is-input", ["kinematics", "{tmp}/k.csv.json", "--mass", "2.16 g", "--out", "{tmp}/k.csv"],
      "metadata file", files={"k.csv.json": TRAJ_TEXT}, misread=True),
    E("kinematics-metadata-is-directory", ["kinematics", "{traj}", "--mass", "2.16 g", "--out", "{tmp}/k.csv"],
      "metadata file", files={"k.csv.json/x": ""}),
    E("sweep-metadata-is-case", ["sweep", "{tmp}/s.csv.json", *GRID, "--out", "{tmp}/s.csv", "--no-progress"],
      "metadata file", files={"s.csv.json": SEED_TEXT}),
    E("continue-metadata-is-case", ["continue", "{tmp}/o.csv.json", "--param", "mass", "--to", "0.36 g", "--out",
                                    "{tmp}/o.csv"], "metadata file", files={"o.csv.json": SEED_TEXT}, misread=True),
    E("optimize-history-metadata-is-out", ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize",
                                           "sink_rate_m_s", "--out", "{tmp}/h.csv.json", "--history", "{tmp}/h.csv"],
      "metadata file"),
    E("solve-table-metadata-is-case", ["solve", "{tmp}/t.csv.json", "--table", "{tmp}/t.csv"], "metadata file",
      files={"t.csv.json": SEED_TEXT}, misread=True),
]


# ---------------------------------------------------------------- hostile2: one quantity, one column; each drop once
def _fall(cols, row):
    return {"h.csv": cols + "\n" + "".join(row(i) + "\n" for i in range(40))}


_KH = ["kinematics", "{tmp}/h.csv", "--mass", "1 g"]
_KM = ["kinematics", "{tmp}/t.csv", "--meta", "{tmp}/m.csv"]
CORPUS += [
    E("kinematics-two-time-columns", _KH, "one time column", misread=True,      # the first was read
      files=_fall("t_s,t_ms,z_m", lambda i: f"{i / 30!r},{i / 30!r},{1 - 0.01 * i!r}")),
    E("kinematics-y-and-y-seed", _KH, "one column per coordinate", misread=True,  # the last was read
      files=_fall("t_s,y_mm,y_seed_mm", lambda i: f"{i / 30!r},{500 + 10 * i!r},{500 + 20 * i!r}")),
    E("kinematics-z-in-two-units", _KH, "one column per coordinate", misread=True,
      files=_fall("t_s,z_m,z_mm", lambda i: f"{i / 30!r},{1 - 0.01 * i!r},{1000 - 20 * i!r}")),
    E("kinematics-two-alpha-columns", _KH, "one column per angle", misread=True,
      files=_fall("t_s,z_m,alpha_deg,alpha_rad", lambda i: f"{i / 30!r},{1 - 0.01 * i!r},{10 * i},{i}")),
    E("kinematics-time-integer-400-digits", _KH, "401 digits",
      files=_fall("t_s,z_m", lambda i: f"{10 ** 400 + i},{1 - 0.01 * i!r}")),
    E("kinematics-y-integer-400-digits", _KH, "y_mm",
      files=_fall("t_s,y_mm", lambda i: f"{i / 30!r},{10 ** 400 + i}")),
    E("kinematics-same-drop-twice", ["kinematics", "{traj}", "{traj}", "--mass", "2.16 g", "--out", "{tmp}/k.csv"],
      "given twice", misread=True),                                            # two rows of one drop
    E("kinematics-same-drop-by-file-and-glob", ["kinematics", "{tmp}/t.csv", "{tmp}/*.csv", "--mass", "2.16 g"],
      "given twice", files=_T, misread=True),
    E("kinematics-meta-two-rows-one-file", _KM, "one row per trajectory", misread=True,
      files={**_T, "m.csv": "file,mass_g\nt.csv,2.16\nt.csv,3.0\n"}),
    E("kinematics-meta-rows-of-other-folders", _KM, "a row for every trajectory", misread=True,
      files={**_T, "m.csv": "file,mass_g\na/t.csv,2.16\nb/t.csv,3.0\n"}),       # both rows as one
    E("kinematics-meta-one-row-two-drops", ["kinematics", "{tmp}/a/t.csv", "{tmp}/b/t.csv", "--meta",
                                            "{tmp}/m.csv"], "the row of both", misread=True,
      files={"a/t.csv": TRAJ_TEXT, "b/t.csv": TRAJ_TEXT, "m.csv": "file,mass_g\nt.csv,2.16\n"}),
    E("kinematics-meta-two-mass-columns", _KM, "one mass column", misread=True,
      files={**_T, "m.csv": "file,mass_g,mass_kg\nt.csv,2.16,5\n"}),
    E("kinematics-meta-mass-nan", _KM, "not 'nan' g", files={**_T, "m.csv": "file,mass_g\nt.csv,nan\n"}),
    E("kinematics-meta-mass-empty", _KM, "mass_g", files={**_T, "m.csv": "file,mass_g,note\nt.csv,,x\n"}),
    E("kinematics-alpha-in-metres", _KH, "an angle unit",
      files=_fall("t_s,z_m,alpha_m", lambda i: f"{i / 30!r},{1 - 0.01 * i!r},{i}")),
]


# ---------------------------------------------------------------- hostile2: counts, run lengths, plain decimals
_A41 = ROOT / "cases" / "samara_controls" / "A41.yaml"
_SIMD = ["simulate", str(DROP), "--t-end", "0.05 s", "--n-out", "5", "--out", "{tmp}/d.csv"]
_CONT = ["continue", str(SEED), "--param", "mass", "--to", "0.36 g"]
_OPT = ["optimize", str(SEED), "--design", "span=30 mm:45 mm", "--minimize", "sink_rate_m_s"]
_FRAMES = {"h.csv": "frame,z_m\n" + "".join(f"{i},{1 - 0.01 * i!r}\n" for i in range(40))}
CORPUS += [
    E("drop-annuli-1e6", _SIMD + ["--set", "annuli=1000000"], "<= 200", timeout=60),              # hung
    E("drop-annuli-1e6-in-case", ["simulate", "{case}", "--t-end", "0.05 s", "--out", "{tmp}/d.csv"], "annuli",
      timeout=60, case=_DROP_TEXT.replace("parameters:\n", "parameters:\n  annuli: {value: 1000000, source: a}\n", 1)),
    E("drop-blades-1e6", _SIMD + ["--set", "blades=1000000"], "<= 64", misread=True),           # ran, exit 0
    E("controls-panels-1e6", ["solve", str(_A41), "--set", "panels=1000000"], "<= 1000", timeout=60),   # hung
    E("simulate-t-end-1e-300-s", ["simulate", str(DROP), "--t-end", "1e-300 s", "--out", "{tmp}/d.csv"], "--t-end",
      misread=True),
    E("simulate-t-end-1e30-s", ["simulate", str(DROP), "--t-end", "1e30 s", "--n-out", "2", "--out", "{tmp}/d.csv"],
      "--t-end"),                                                                               # CVODES, exit 3
    E("simulate-t-end-a-year", ["simulate", str(DROP), "--t-end", "1 year", "--n-out", "2", "--out", "{tmp}/d.csv"],
      "--t-end"),
    E("continue-to-the-start", ["continue", str(SEED), "--param", "mass", "--to", "0.35 g"], "other than the start",
      misread=True),                                                          # one point, "reached p_max"
    E("continue-from-equals-to", ["continue", str(SEED), "--param", "mass", "--from", "0.4 g", "--to", "400 mg"],
      "other than the start", misread=True),
    E("continue-fold-out-txt", _CONT + ["--fold-in", "pitch_angle=-20 deg:0 deg", "--fold-out", "{tmp}/f.txt"],
      "--fold-out", misread=True),                                            # exit 0, nothing said
    E("tol-underscore", ["solve", str(SEED), "--tol", "1_0e-9"], "--tol", misread=True),     # float(): 1e-8
    E("case-tolerance-underscore", SOLVE, "numerics.tolerance", misread=True, case=numerics('  tolerance: "1_0e-9"\n')),
    E("sweep-tol-underscore", _SW + ["--tol", "1_0e-9"], "--tol", misread=True),
    E("rtol-underscore", _SIMD + ["--rtol", "1_0e-9"], "--rtol", misread=True),
    E("ds-underscore", _CONT + ["--ds", "0.0_1"], "--ds", misread=True),
    E("ds-max-hex-float", _CONT + ["--ds-max", "0x1p-3"], "--ds-max"),
    E("fold-margin-underscore", _OPT + ["--fold-margin", "0.1_0"], "--fold-margin", misread=True),
    E("fps-underscore", ["kinematics", "{tmp}/h.csv", "--mass", "1 g", "--fps", "3_0"], "--fps", files=_FRAMES,
      misread=True),
]


# ---------------------------------------------------------------- hostile2: fit --data (measured values, their sd, conditions)
_AP = ROOT / "cases" / "seed001" / "acer_palmatum.yaml"
_FIT = ["fit", str(_AP), "--data", "{tmp}/d.csv", "--free", "lift_slope_2d"]
CORPUS += [
    E("fit-measured-text", _FIT, "sink_rate_m_s row 2", misread=True,           # read as not measured
      files={"d.csv": "mass_g,sink_rate_m_s\n0.32,1.2\n0.38,fast\n0.35,1.25\n"}),
    E("fit-measured-fullwidth", _FIT, "sink_rate_m_s row 1", misread=True,
      files={"d.csv": "mass_g,sink_rate_m_s\n0.32,\uff11.2\n0.38,1.3\n0.35,1.25\n"}),
    E("fit-measured-inf", _FIT, "sink_rate_m_s row 2", files={"d.csv": "mass_g,sink_rate_m_s\n0.32,1.2\n0.38,inf\n"}),
    E("fit-measured-1e308", _FIT, "at most 1e30", files={"d.csv": "mass_g,sink_rate_m_s\n0.32,1.2\n0.38,1e308\n"}),
    E("fit-sd-negative", _FIT, "positive standard deviation", misread=True,     # weighted by |y| instead
      files={"d.csv": "mass_g,sink_rate_m_s,sink_rate_sd_m_s\n0.32,1.2,-0.05\n0.38,1.3,-0.05\n"}),
    E("fit-sd-text", _FIT, "sink_rate_sd_m_s row 1", misread=True,
      files={"d.csv": "mass_g,sink_rate_m_s,sink_rate_sd_m_s\n0.32,1.2,small\n0.38,1.3,0.05\n"}),
    E("fit-condition-negative-mass", _FIT, "mass_g row 1",                     # IPOPT's ill-posed traceback
      files={"d.csv": "mass_g,sink_rate_m_s\n-0.32,1.2\n0.38,1.3\n"}),
    E("fit-condition-1e308", _FIT, "mass_g row 1", files={"d.csv": "mass_g,sink_rate_m_s\n1e308,1.2\n0.38,1.3\n"}),
    E("fit-condition-in-two-units", _FIT, "one column per condition", misread=True,
      files={"d.csv": "mass_g,mass_kg,sink_rate_m_s\n0.32,0.1,1.2\n0.38,0.1,1.3\n"}),
    E("fit-output-in-two-columns", _FIT, "one column per measured output", misread=True,
      files={"d.csv": "mass_g,sink_rate_m_s,descent_speed_m_s\n0.32,1.2,2.0\n0.38,1.3,2.0\n"}),
    E("fit-free-twice", ["fit", str(_AP), "--data", "{tmp}/d.csv", "--free", "lift_slope_2d,lift_slope_2d"],
      "each parameter once", files={"d.csv": "mass_g,sink_rate_m_s\n0.32,1.2\n0.38,1.3\n"}),
    # sds for some outputs only: the others were weighted by 100 % of their value, the misfit test off
    E("fit-sd-for-some-outputs", _FIT, "spin_rate_hz: an sd column for every fitted output or for none", misread=True,
      files={"d.csv": "mass_g,sink_rate_m_s,sink_rate_sd_m_s,spin_rate_hz\n0.32,1.2,0.01,12\n0.38,1.3,0.01,13\n"}),
    E("fit-sd-cell-empty", _FIT, "sink_rate_sd_m_s row 2: the sd of every measured sink_rate_m_s", misread=True,
      files={"d.csv": "mass_g,sink_rate_m_s,sink_rate_sd_m_s\n0.32,1.2,0.01\n0.38,1.3,\n0.35,1.25,0.01\n"}),
    E("fit-outputs-twice", _FIT + ["--outputs", "sink_rate_m_s,sink_rate_m_s"], "each output once", misread=True,
      files={"d.csv": "mass_g,sink_rate_m_s\n0.32,1.2\n0.38,1.3\n"}),
    E("fit-outputs-empty", _FIT + ["--outputs", ""], "--outputs: a value; it is empty", misread=True,
      files={"d.csv": "mass_g,sink_rate_m_s\n0.32,1.2\n0.38,1.3\n"}),
]


# ---------------------------------------------------------------- hostile2: sweep values given twice
CORPUS += [
    E("sweep-values-twice", ["sweep", str(SEED), "--grid", "mass=0.3 g,300 mg", "--out", "{tmp}/s.csv",
                             "--no-progress"], "each value once", misread=True),      # one point, two rows
]


# ---------------------------------------------------------------- hostile2: stats (filters, factors, summary columns)
_ST = ["stats", "{summary}", "--response", "u", "--by", "mass_g"]
_STS = ["stats", "{tmp}/s.csv", "--response", "u", "--by", "mass_g"]
_STD = ["stats", "{tmp}/s.csv", "--response", "descent_speed_m_s", "--by", "mass_g"]
CORPUS += [
    E("stats-where-underscore", _ST + ["--where", "radius_curvature_mm=6_5"], "--where", misread=True),  # read 65
    E("stats-where-twice", _ST + ["--where", "psi_deg=0,psi_deg=6"], "given twice"),
    E("stats-where-nan", _ST + ["--where", "psi_deg=nan"], "--where"),
    E("stats-by-twice", ["stats", "{summary}", "--response", "u", "--by", "mass_g,mass_g"], "given twice",
      misread=True),                                                         # every test twice
    E("stats-by-is-response", ["stats", "{summary}", "--response", "u_mean_m_s", "--by", "u_mean_m_s"],
      "other than the response", misread=True),
    E("stats-summary-std-negative", _STS, "u_std_m_s row 1", misread=True,
      files={"s.csv": "mass_g,n_drops,u_mean_m_s,u_std_m_s\n1,10,0.1,-0.01\n2,10,0.2,-0.02\n"}),
    E("stats-summary-no-drops", _STS, "n_drops row 1", misread=True,
      files={"s.csv": "mass_g,n_drops,u_mean_m_s,u_std_m_s\n1,0,0.1,0.01\n2,0,0.2,0.02\n"}),
    E("stats-summary-half-drops", _STS, "n_drops row 1", misread=True,
      files={"s.csv": "mass_g,n_drops,u_mean_m_s,u_std_m_s\n1,2.5,0.1,0.01\n2,3.5,0.2,0.02\n"}),
    E("stats-summary-1e300-drops", _STS, "n_drops row 1", misread=True,
      files={"s.csv": "mass_g,n_drops,u_mean_m_s,u_std_m_s\n1,1e300,0.1,0.01\n2,1e300,0.2,0.02\n"}),
    E("stats-summary-mean-text", _STS, "u_mean_m_s row 2", misread=True,
      files={"s.csv": "mass_g,n_drops,u_mean_m_s,u_std_m_s\n1,5,0.1,0.01\n2,5,slow,0.02\n1,5,0.3,0.01\n"}),
    E("stats-response-text", _STD, "descent_speed_m_s row 1", misread=True,
      files={"s.csv": "descent_speed_m_s,mass_g\nfast,1\n1,2\n2,1\n3,2\n"}),
    E("stats-response-inf", _STD, "descent_speed_m_s row 1",
      files={"s.csv": "descent_speed_m_s,mass_g\ninf,1\n1,2\n2,1\n3,2\n"}),
]


# ---------------------------------------------------------------- hostile2: --set of a parameter the options do not use
CORPUS += [        # each was accepted, shown as "override: set from --set" and ignored, exit 0
    E("set-held-cone-angle-with-coning-free", _SIMD + ["--set", "held_cone_angle=0.3 rad"], "not used with",
      misread=True),
    E("set-spin-inertia-with-coning-free", ["show", str(DROP), "--set", "spin_inertia=1e-9 kg*m^2"], "not used with",
      misread=True),
    E("set-area-with-the-chord-law", ["show", str(DROP), "--set", "area=100 mm^2"], "not used with", misread=True),
    E("set-release-cone-with-coning-held", ["show", str(DROP), "--set", "coning=held", "--set",
                                            "held_cone_angle=0.3 rad", "--set", "spin_inertia=1e-9 kg*m^2", "--set",
                                            "release.cone_angle=10 deg"], "release.cone_angle", misread=True),
]


# ---------------------------------------------------------------- hostile2: plot options a table does not use
_ROWS = {"b.csv": "parameter,mass_kg,sink_rate_m_s\nmass,0.0003,1.3\nmass,0.00031,1.31\n"}
_PL = ["plot", "{tmp}/b.csv", "--out", "{tmp}/p.png"]
CORPUS += [        # each drew the figure as if the option were not there, exit 0
    E("plot-bars-with-x-unit", _PL + ["--x-unit", "m"], "--x-unit", files=_ROWS, misread=True),
    E("plot-y-no-names", _PL + ["--y", ","], "--y", files=_ROWS, misread=True),
    E("plot-alpha-for-a-branch-table", _PL + ["--alpha", "50 deg"], "--alpha", files=_ROWS, misread=True),
    E("plot-table-fifo", ["plot", "{tmp}/fifo.csv", "--out", "{tmp}/p.png"], "FIFO", setup="fifo-csv",
      timeout=20),                                                      # said "no such file"
]


# ---------------------------------------------------------------- hostile2: validate
CORPUS += [
    E("validate-case-twice", ["validate", str(SEED), str(SEED), "--out", "{tmp}/v.json"], "given twice",
      misread=True),                                               # solved and listed twice
    E("validate-case-and-its-folder", ["validate", "{tmp}/d", "{tmp}/d/c.yaml"], "given twice",
      files={"d/c.yaml": SEED_TEXT}, misread=True),
    E("validate-out-not-json", ["validate", str(SEED), "--out", "{tmp}/v.txt"], ".json", misread=True),
    E("validate-json-and-markdown", ["validate", str(SEED), "--json", "--markdown"], "--markdown",
      misread=True),                                               # --markdown ignored
]


# ---------------------------------------------------------------- hostile2: whole numbers are digits
CORPUS += [
    E("n-out-underscore", _SIMD[:4] + ["--n-out", "1_0", "--out", "{tmp}/d.csv"], "--n-out", misread=True),  # int(): 10
    E("dpi-underscore", ["plot", str(SEED), "--dpi", "1_00", "--out", "{tmp}/p.png"], "--dpi", misread=True),
    # round 2 of the audits: 2400 dpi drew a 534 M-pixel PNG (4.8 GB); a --beta range used its first angle
    E("uncertainty-range-without-the-value", ["uncertainty", str(SEED), "--range", "mass=0.30 g:0.34 g"],
      "a range that holds the case's value", misread=True),
    E("dpi-too-many-pixels", ["plot", str(SEED), "--dpi", "2400", "--out", "{tmp}/p.png"], "M pixels"),
    E("coefficients-beta-range", ["coefficients", str(AIRPLANE), "--alpha", "60 deg", "--omega", "0.3", "--beta",
                                  "0 deg:5 deg:3"], "one sideslip angle", misread=True),
]


# ---------------------------------------------------------------- hostile2: solve's tables end in .csv or .parquet
CORPUS += [        # t.txt was written as a CSV, with an unchecked t.txt.json beside it
    E("solve-table-txt", ["solve", str(SEED), "--table", "{tmp}/t.txt"], ".csv or .parquet", misread=True),
    E("solve-nodes-txt", ["solve", str(DEC), "--nodes", "{tmp}/n.txt"], ".csv or .parquet", misread=True),
]


# ---------------------------------------------------------------- hostile2: a frame rate the record contradicts
CORPUS += [
    E("kinematics-fps-against-time-column", ["kinematics", "{traj}", "--mass", "2.16 g", "--fps", "1500"],
      "would not be used", misread=True),          # ignored beside t_s (30 frames/s), exit 0
]


# ---------------------------------------------------------------- hostile2: an angle of attack beyond the tables
CORPUS += [        # 200 deg gave C_N -0.838 with exit 0, -160 deg (the same angle) -0.887
    E("coefficients-alpha-200deg", ["coefficients", str(AIRPLANE), "--alpha", "200 deg", "--omega", "0.3"],
      "--alpha", misread=True),
    E("coefficients-alpha-grid-beyond", ["coefficients", str(AIRPLANE), "--alpha", "0 deg:720 deg:5", "--omega",
                                         "0.3"], "--alpha", misread=True),
]


# ---------------------------------------------------------------- hostile2: a swept parameter the equilibrium does not take
CORPUS += [        # each was a KeyError traceback
    E("sweep-grid-unused-parameter", ["sweep", str(DROP), "--grid", "held_cone_angle=0.1 rad:0.2 rad:2", "--out",
                                      "{tmp}/s.csv", "--no-progress"], "held_cone_angle", timeout=60),
    E("sweep-grid-initial-state", ["sweep", str(DROP), "--grid", "release.spin_rate=0 rad/s:1 rad/s:2", "--out",
                                   "{tmp}/s.csv", "--no-progress"], "release.spin_rate", timeout=60),
    E("continue-fold-in-unused-parameter", ["continue", str(_A41), "--param", "mass", "--to", "4 g", "--fold-in",
                                            "roll_inertia=1e-9 kg*m^2:2e-9 kg*m^2"], "roll_inertia", timeout=60),
]


# ---------------------------------------------------------------- hostile2: a reference value that is no number
CORPUS += [
    E("reference-value-inf", SHOW, "reference.free_flight.values.sink_rate_m_s", misread=True,    # shown, exit 0
      case=_DROP_TEXT.replace("sink_rate_m_s: 1.2", "sink_rate_m_s: .inf")),
    E("reference-value-1e300", SHOW, "reference.free_flight.values.sink_rate_m_s", misread=True,
      case=_DROP_TEXT.replace("sink_rate_m_s: 1.2", "sink_rate_m_s: 1.0e+300")),
]


# ---------------------------------------------------------------- hostile2: track's uneven views refused in one line
def _white_png():
    import numpy as np
    import cv2

    return cv2.imencode(".png", np.full((48, 64), 255, np.uint8))[1].tobytes()


_WHITE = _white_png()
CORPUS += [        # the frame-count warning was a second line beside the refusal
    E("track-uneven-views-no-seed", ["track", "--front", "{tmp}/f", "--bottom", "{tmp}/b", "--fps", "1500", "--scale",
                                     "0.1 mm", "--out", "{tmp}/o.csv"], "found in none",
      files={"f/a.png": _WHITE, "f/b.png": _WHITE, "b/a.png": _WHITE}),
]


# ---------------------------------------------------------------- hostile5: file names, table headers, summaries
_TRAJ_TEXT = TRAJ.read_text(encoding="utf-8")
_TRAJ_BODY = "".join(ln for ln in _TRAJ_TEXT.splitlines(keepends=True) if not ln.startswith("#"))
_SUMMARY_HEAD = "psi_deg,radius_curvature_mm,mass_g,n_drops,u_mean_m_s,u_std_m_s,f_mean_Hz,f_std_Hz\n"
_SUMMARY_ROWS = ("0,20,0.54,10,0.08,0.003,0.9,0.02\n0,20,1.2,10,0.1,0.004,0.9,0.02\n"
                 "0,20,1.2,10,0.11,0.004,0.9,0.02\n0,20,0.54,10,0.09,0.003,0.9,0.02\n")
_NOT_UTF8 = b"\xff".decode("utf-8", "surrogateescape")       # how Python holds the byte 0xff of a file name
CORPUS += [   # output names written as typed, control characters and all (exit 0)
    E("out-name-with-soh", ["solve", str(SEED), "--table", "{tmp}/a\x01b.csv"], "control characters", misread=True),
    E("out-name-with-tab", ["sweep", str(SEED), *GRID, "--out", "{tmp}/a\tb.csv"], "control characters",
      misread=True),
    E("plot-out-with-escape", ["plot", str(SEED), "--out", "{tmp}/a\x1b[2Jb.png"], "control characters",
      misread=True),
    E("out-name-with-line-separator", ["validate", str(SEED), "--out", "{tmp}/a\u2028b.json"],
      "control characters", misread=True),
    E("out-name-with-newline-in-folder", ["continue", str(SEED), "--param", "mass", "--to", "0.36 g", "--out",
                                          "{tmp}/d\n/b.csv"], "control characters", files={"d\n/x": ""}),
    E("out-trailing-slash", ["solve", str(SEED), "--table", "{tmp}/o.csv/"], "not a folder", misread=True),
    E("out-dot", ["stats", "{summary}", "--response", "u", "--by", "mass_g", "--out", "."], "not a folder"),
    E("out-name-not-utf8", ["kinematics", "{traj}", "--out", "{tmp}/k" + _NOT_UTF8 + ".csv"], "UTF-8",
      misread=True),
    # an input named in another code page: a traceback in matplotlib (plot) and in pyarrow (kinematics --out)
    E("case-name-not-utf8", ["plot", "{tmp}/s" + _NOT_UTF8 + ".yaml", "--out", "{tmp}/p.png"], "UTF-8",
      files={"s" + _NOT_UTF8 + ".yaml": SEED_TEXT}),
    E("trajectory-name-not-utf8", ["kinematics", "{tmp}/t" + _NOT_UTF8 + ".csv", "--out", "{tmp}/k.csv"], "UTF-8",
      files={"t" + _NOT_UTF8 + ".csv": _TRAJ_TEXT}),
    E("trajectory-folder-name-not-utf8", ["kinematics", "{tmp}/d", "--out", "{tmp}/k.csv"], "UTF-8",
      files={"d/a.csv": _TRAJ_TEXT, "d/b" + _NOT_UTF8 + ".csv": _TRAJ_TEXT}),
    # a refused drop after good ones left OUT.parts/drops.jsonl behind
    E("kinematics-bad-drop-after-good-one", ["kinematics", "{tmp}/a.csv", "{tmp}/b.csv", "--out", "{tmp}/k.csv"],
      "one row of data", files={"a.csv": _TRAJ_TEXT, "b.csv": "t_s,y_mm\n"}),
    # a NUL in a column name: the column was ignored, one wing tip of two read (rotation 3.77 Hz, not 1.87)
    E("kinematics-nul-in-column-name", ["kinematics", "{tmp}/t.csv"], "control characters", misread=True,
      files={"t.csv": _TRAJ_BODY.replace("x_tip2_px", "x_tip2\x00_px", 1)}),
    E("kinematics-tab-separated", ["kinematics", "{tmp}/t.csv"], "separated by tabs",
      files={"t.csv": _TRAJ_BODY.replace(",", "\t")}),
    E("stats-semicolon-decimal-comma", ["stats", "{tmp}/s.csv", "--response", "u", "--by", "mass_g"],
      "separated by ';'", files={"s.csv": (_SUMMARY_HEAD + _SUMMARY_ROWS).replace(",", ";").replace(".", ",")}),
    E("fit-data-semicolons", ["fit", str(_AP), "--data", "{tmp}/d.csv", "--free", "lift_slope_2d"],
      "separated by ';'", files={"d.csv": "mass_g;sink_rate_m_s\n0,32;1,2\n0,38;1,3\n"}),
    # a configuration's mean without its std (an empty cell, a row cut short): every test NaN, exit 0
    E("stats-summary-std-empty", ["stats", "{tmp}/s.csv", "--response", "u", "--by", "mass_g"], "its std is empty",
      misread=True, files={"s.csv": _SUMMARY_HEAD + _SUMMARY_ROWS + "0,20,0.54,10,0.5,,0.9,0.02\n"}),
    E("stats-summary-row-cut-short", ["stats", "{tmp}/s.csv", "--response", "u", "--by", "mass_g"],
      "the file may be cut off", misread=True, files={"s.csv": _SUMMARY_HEAD + _SUMMARY_ROWS + "0,20,0.54,10,0.5"}),
    # the refusal quoted the whole cell and every column name: one line of 2 MB, one of 149 kB
    E("kinematics-cell-of-2-mb", ["kinematics", "{tmp}/t.csv"], "(2000000 characters)",
      files={"t.csv": "t_s,y_mm\n" + "1" * 2_000_000 + ",1\n"}),
    E("stats-20000-columns", ["stats", "{tmp}/s.csv", "--response", "u", "--by", "mass_g"], "more)",
      files={"s.csv": ",".join(f"c{i}" for i in range(20000)) + "\n" + ",".join(["1"] * 20000) + "\n"}),
    E("plot-x-among-20000-columns", ["plot", "{tmp}/s.csv", "--x", "zz", "--out", "{tmp}/p.png"], "more)",
      files={"s.csv": ",".join(f"c{i}" for i in range(20000)) + "\n" + ",".join(["12"] * 20000) + "\n"
             + ",".join(["34"] * 20000) + "\n"}),
]


# ---------------------------------------------------------------- hostile5: an option given twice (argparse keeps the last)
CORPUS += [
    E("tol-twice", ["solve", str(SEED), "--tol", "1e-12", "--tol", "1e-6"], "given twice", misread=True),
    E("continue-to-twice", ["continue", str(SEED), "--param", "mass", "--to", "0.36 g", "--to", "0.4 g"],
      "given twice", misread=True),
    E("continue-max-steps-twice-abbreviated", ["continue", str(SEED), "--param", "mass", "--to", "0.36 g",
                                               "--max-st", "3", "--max-steps", "400"], "given twice", misread=True),
    E("sweep-out-twice", ["sweep", str(SEED), *GRID, "--out", "{tmp}/a.csv", "--out", "{tmp}/b.csv"], "given twice",
      misread=True),
    E("optimize-minimize-twice", ["optimize", str(SEED), "--design", "mass=0.3 g:0.4 g", "--minimize",
                                  "sink_rate_m_s", "--minimize", "spin_rate_hz"], "given twice", misread=True),
    E("simulate-t-end-twice", ["simulate", str(DROP), "--t-end", "1 s", "--t-end=0.01 s", "--out", "{tmp}/s.csv"],
      "given twice", misread=True),
    E("kinematics-mass-twice", ["kinematics", "{traj}", "--mass", "2.16 g", "--mass", "3 g"], "given twice",
      misread=True),
    E("quiet-and-verbose", ["solve", str(SEED), "-q", "-v"], "one log level", misread=True),
    E("quiet-before-verbose-after", ["-q", "show", str(SEED), "--verbose"], "one log level", misread=True),
    # pandas renamed the second column 'mass_g.1' and it was plotted as another quantity
    E("plot-duplicate-columns", ["plot", "{tmp}/b.csv", "--out", "{tmp}/p.png"], "given twice", misread=True,
      files={"b.csv": "parameter,mass,sink_rate_m_s,sink_rate_m_s\nmass,0.0003,1.3,1.2\nmass,0.00031,1.31,1.1\n"}),
    # a denormal reduced spin rate or sideslip was shown as 9.99989e-321
    E("coefficients-omega-denormal", ["coefficients", str(AIRPLANE), "--alpha", "30 deg", "--omega", "1e-320"],
      "magnitude", misread=True),
    E("coefficients-beta-denormal", ["coefficients", str(AIRPLANE), "--alpha", "30 deg", "--omega", "0.1", "--beta",
                                     "1e-320 deg"], "magnitude", misread=True),
]


# ---------------------------------------------------------------- running an entry
def prepare(entry: Entry, tmp: Path) -> list:
    """Write the entry's files into ``tmp`` and return its argv with placeholders filled."""
    import os

    tmp = Path(tmp)
    if entry.case is not None:
        data = entry.case.encode("utf-8") if isinstance(entry.case, str) else entry.case
        (tmp / "case.yaml").write_bytes(data)
    for name, content in entry.files.items():
        p = tmp / name
        p.parent.mkdir(parents=True, exist_ok=True)
        (p.write_bytes if isinstance(content, bytes) else p.write_text)(content)
    if entry.setup == "fifo":
        os.mkfifo(tmp / "fifo.yaml")
    if entry.setup == "fifo-csv":
        os.mkfifo(tmp / "fifo.csv")
    if entry.setup == "fifo-frame":
        (tmp / "frames").mkdir(exist_ok=True)
        os.mkfifo(tmp / "frames" / "a.png")
    if entry.setup == "unreadable":
        os.chmod(tmp / "locked.yaml", 0)
    if entry.setup == "big-csv":         # a table past the 64 MB cap: a header, a row, then a sparse tail
        with open(tmp / "big.csv", "wb") as fh:
            fh.write(b"mass_kg,sink_rate_m_s\n0.0003,1.2\n")
            fh.truncate(65 * 1024 ** 2)
    for name, target in entry.links.items():
        if target.startswith("hard:"):
            os.link(tmp / target[5:], tmp / name)
        else:
            os.symlink(target, tmp / name)
    subs = {"tmp": str(tmp), "case": str(tmp / "case.yaml"), "seed": str(SEED), "dec": str(DEC),
            "traj": str(TRAJ), "summary": str(SUMMARY), "cases": str(ROOT / "cases")}
    out = []
    for a in entry.argv:
        for k, v in subs.items():
            a = a.replace("{" + k + "}", v)
        out.append(a)
    return out


def listing(tmp: Path) -> set:
    """Every path under ``tmp`` (to show that a refused command wrote nothing)."""
    return {str(p.relative_to(tmp)) for p in Path(tmp).rglob("*")}


def clean_refusal(code: int, err: str) -> bool:
    """Exit 2 and one line (argparse's usage lines aside), no traceback."""
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    if code != 2 or "Traceback (most recent call last)" in err or not lines:
        return False
    if lines[0].startswith("usage:"):            # argparse: usage lines, then one error line
        return "error:" in lines[-1]
    return len(lines) == 1 and lines[0].startswith("samara")


def install_fault(name: str, setattr_) -> None:
    """Inject a fault: ``setattr_(obj, attr, value)`` (pytest's monkeypatch.setattr, or setattr)."""
    import builtins
    import io
    import os

    if name == "permission":
        real_open, real_bopen = os.open, builtins.open

        def deny(path, *a, **k):
            if str(path).endswith("locked.yaml"):
                raise PermissionError(13, "Permission denied", str(path))
            return real_open(path, *a, **k)

        def bdeny(path, *a, **k):
            if str(path).endswith("locked.yaml"):
                raise PermissionError(13, "Permission denied", str(path))
            return real_bopen(path, *a, **k)

        setattr_(os, "open", deny)
        setattr_(builtins, "open", bdeny)
        setattr_(io, "open", bdeny)          # pathlib opens through io.open

# ---------------------------------------------------------------- lead: left by hostile2 in files it did not own
CORPUS += [
    E("uncertainty-samples-underscore", ["uncertainty", str(SEED), "--samples", "1_0"], "--samples", misread=True),
    E("sensitivity-top-underscore", ["sensitivity", str(SEED), "--top", "1_0"], "--top", misread=True),
    E("airplane-fuselage-strips-huge", ["solve", str(AIRPLANE),
                                        "--set", "fuselage.strips=1000000"], "fuselage.strips"),
]
CORPUS += [
    E("uncertainty-range-twice", ["uncertainty", str(SEED), "--range", "mass=0.3 g:0.4 g", "--range",
                                  "mass=0.31 g:0.4 g", "--samples", "4"], "given twice", misread=True),
    E("uncertainty-sd-twice", ["uncertainty", str(SEED), "--sd", "mass=0.01 g", "--sd", "mass=0.02 g",
                               "--samples", "4"], "given twice", misread=True),
    E("uncertainty-range-unused-parameter", ["uncertainty", str(ROOT / "cases" / "samara_controls" / "A41.yaml"),
                                             "--range", "roll_inertia=1e-9 kg*m^2:2e-9 kg*m^2", "--samples", "4"],
      "not used with"),
    E("sensitivity-json-and-markdown", ["sensitivity", str(SEED), "--json", "--markdown"], "--markdown", misread=True),
    E("sensitivity-output-twice", ["sensitivity", str(SEED), "--outputs", "sink_rate_m_s", "sink_rate_m_s"],
      "named twice", misread=True),
]

# ---------------------------------------------------------------- hostile3: case files of every model
CONTROLS = ROOT / "cases" / "samara_controls" / "A41.yaml"
CONTROLS_TEXT = CONTROLS.read_text(encoding="utf-8")
DEC_TEXT = DEC.read_text(encoding="utf-8")
AIRPLANE_TEXT = AIRPLANE.read_text(encoding="utf-8")


def text_with(text: str, pattern: str, repl: str) -> str:
    out, n = re.subn(pattern, repl, text, count=1)
    assert n, pattern
    return out


CORPUS += [   # pint holds angles dimensionless: an angle unit on a number without one was converted
    E("controls-drag-in-deg", SHOW, "an angle unit", misread=True,
      case=text_with(CONTROLS_TEXT, r"profile_drag:   \{value: 0\.027,", "profile_drag:   {value: 2 deg,")),
    E("controls-drag-in-turns", SHOW, "an angle unit", misread=True,
      case=text_with(CONTROLS_TEXT, r"profile_drag:   \{value: 0\.027,", "profile_drag:   {value: 0.027 turn,")),
    E("decelerator-crossflow-factor-in-rad", SHOW, "an angle unit", misread=True,
      case=text_with(DEC_TEXT, r"crossflow_factor: +\{value: 0\.549,", "crossflow_factor: {value: 0.549 rad,")),
    E("airplane-thickness-in-deg", SHOW, "an angle unit", misread=True,
      case=text_with(AIRPLANE_TEXT, r"thickness_ratio: \{value: 0\.12,", "thickness_ratio: {value: 6.9 deg,")),
    E("set-mass-times-radian", ["show", str(SEED), "--set", "mass=0.35 g*rad"], "an angle unit"),
]

# ---------------------------------------------------------------- hostile3: videos and image folders
# OpenCV's and FFmpeg's own messages were more lines on stderr beside the refusal (seen in a subprocess)
_WHITE_HALF = __import__("cv2").imencode(".png", __import__("numpy").full((24, 32), 255, "uint8"))[1].tobytes()
# two folders of the same images: one recording given as both views is refused before it is read (hostile4)
_TRACK_F = ["track", "--front", "{tmp}/f", "--bottom", "{tmp}/g", "--fps", "30", "--scale", "0.1 mm", "--out",
            "{tmp}/o.csv"]


def _both_views(images: dict) -> dict:
    return {f"{view}/{name}": data for view in ("f", "g") for name, data in images.items()}


_TRACK_V = ["track", "--front", "{tmp}/v.mp4", "--bottom", "{tmp}/v.mp4", "--fps", "30", "--scale", "0.1 mm",
            "--out", "{tmp}/o.csv"]
CORPUS += [
    E("track-empty-mp4", _TRACK_V, "a video file OpenCV can read", files={"v.mp4": b""}),
    E("track-text-named-mp4", _TRACK_V, "a video file OpenCV can read", files={"v.mp4": "not a video\n"}),
    E("track-folder-one-corrupt-png", _TRACK_F, "an image file OpenCV can read",
      files=_both_views({"a.png": _WHITE, "b.png": b"\x89PNG\r\n\x1a\n garbage", "c.png": _WHITE})),
    E("track-folder-empty-png", _TRACK_F, "an image file OpenCV can read",
      files=_both_views({"a.png": _WHITE, "b.png": b"", "c.png": _WHITE})),
    E("track-folder-mixed-sizes", _TRACK_F, "frames of one size",
      files=_both_views({"a.png": _WHITE, "b.png": _WHITE_HALF, "c.png": _WHITE})),
]
CORPUS += [
    E("spin-range-1e30-hz", ["spin", str(CONTROLS), "--range", "1:1e30 Hz"], "magnitude"),
    E("spin-range-1e-40-rad-s", ["spin", str(CONTROLS), "--range", "1e-40:8 rad/s"], "magnitude"),
]

# ---------------------------------------------------------------- hostile4: repetitions, conflicts, tables, outputs
_VIDEO = ROOT / "cases" / "seed002" / "rendered_drop"
_SUMMARY_ROWS = "".join(ln + "\n" for ln in SUMMARY.read_text(encoding="utf-8").splitlines() if not ln.startswith("#"))
_TRAJ_ROWS = TRAJ.read_text(encoding="utf-8")
_PLOT = ["plot", "{tmp}/t.csv", "--out", "{tmp}/p.png"]
_TWO_ROWS = "mass_kg,sink_rate_m_s\n0.0003,1\n0.0004,1.2\n"
_NO_REFERENCE = SEED_TEXT[:SEED_TEXT.index("\nreference:")] + "\n"
_BAD_MASS = mass("0.35 q")
CORPUS += [   # an option of one value given twice: argparse kept the last, the first was dropped (exit 0)
    E("option-twice-tol", ["solve", str(SEED), "--tol", "1e-8", "--tol", "1e-9"], "given twice", misread=True),
    E("option-twice-table", ["solve", str(SEED), "--table", "{tmp}/a.csv", "--table", "{tmp}/b.csv"], "given twice",
      misread=True),
    E("option-twice-continue-to", ["continue", str(SEED), "--param", "mass", "--to", "0.4 g", "--to", "0.36 g"],
      "given twice", misread=True),
    E("option-twice-spin-range", ["spin", str(SEED), "--range", "1:100 rad/s", "--range", "1:50 rad/s"],
      "given twice", misread=True),
    E("option-twice-kinematics-mass", ["kinematics", "{traj}", "--mass", "0.4 g", "--mass", "0.5 g"], "given twice",
      misread=True),
    E("option-twice-stats-response", ["stats", "{summary}", "--response", "u", "--response", "f", "--by", "mass_g"],
      "given twice", misread=True),
    E("option-twice-coefficients-omega", ["coefficients", str(AIRPLANE), "--alpha", "40 deg", "--omega", "0.3",
                                          "--omega", "0.4"], "given twice", misread=True),
    E("option-twice-sensitivity-top", ["sensitivity", str(SEED), "--top", "2", "--top", "3"], "given twice",
      misread=True),
    E("option-twice-sweep-samples", ["sweep", str(SEED), "--lhs", "mass=0.3 g:0.4 g", "--samples", "2", "--samples",
                                     "3", "--out", "{tmp}/s.csv", "--no-progress"], "given twice", misread=True),
    E("option-twice-track-fps", ["track", "--front", str(_VIDEO / "front.avi"), "--bottom", str(_VIDEO / "bottom.avi"),
                                 "--fps", "30", "--fps", "60", "--scale", "0.1 mm", "--out", "{tmp}/t.csv"],
      "given twice", misread=True),
    E("outputs-twice-roots", ["roots", str(SEED), "--outputs", "sink_rate_m_s", "sink_rate_m_s"], "each output once",
      misread=True),
    E("outputs-twice-continue", ["continue", str(SEED), "--param", "mass", "--to", "0.36 g", "--outputs",
                                 "sink_rate_m_s", "sink_rate_m_s"], "each output once", misread=True),
    E("near-name-twice", ["sensitivity", str(SEED), "--near", "sink_rate_m_s=1,sink_rate_m_s=2"], "given twice",
      misread=True),
    E("near-underscore", ["sensitivity", str(SEED), "--near", "sink_rate_m_s=1_0"], "NAME=NUMBER", misread=True),
    E("sensitivity-assumed-none-marked", ["sensitivity", str(SEED), "--assumed"], "marks none", misread=True),
    E("sweep-grid-start-equals-stop", ["sweep", str(SEED), "--grid", "mass=0.3 g:300 mg:3", "--out", "{tmp}/s.csv",
                                       "--no-progress"], "START and STOP that differ", misread=True),
    E("coefficients-grid-start-equals-stop", ["coefficients", str(AIRPLANE), "--alpha", "40 deg:40 deg:3",
                                              "--omega", "0.3"], "START and STOP that differ", misread=True),
    E("validate-case-without-reference", ["validate", "{case}"], "it has none", case=_NO_REFERENCE, misread=True),
    E("validate-bad-case-leaves-no-journal", ["validate", "{case}", "--out", "{tmp}/v.json"], "parameters.mass",
      case=_BAD_MASS),
    E("kinematics-bad-second-drop-leaves-no-journal", ["kinematics", "{tmp}/a.csv", "{tmp}/b.csv", "--out",
                                                       "{tmp}/k.csv"], "b.csv",
      files={"a.csv": _TRAJ_ROWS, "b.csv": "t_s,x_seed_px\n0,1\n"}),
    E("track-one-recording-as-both-views", ["track", "--front", str(_VIDEO / "front.avi"), "--bottom",
                                            str(_VIDEO / "front.avi"), "--fps", "30", "--scale", "0.1 mm", "--out",
                                            "{tmp}/t.csv"], "the same file", misread=True),
    E("out-name-newline", ["continue", str(SEED), "--param", "mass", "--to", "0.36 g", "--out", "{tmp}/a\nb.csv"],
      "control characters", misread=True),
    E("table-name-tab", ["solve", str(SEED), "--table", "{tmp}/a\tb.csv"], "control characters", misread=True),
    # tables: a row cut off, text among numbers, a column twice, a magnitude beyond 1e30
    E("stats-table-cut-off-mid-line", ["stats", "{tmp}/s.csv", "--response", "u", "--by", "mass_g"], "cut off",
      files={"s.csv": _SUMMARY_ROWS[:500]}, misread=True),
    E("fit-data-short-row", ["fit", str(_AP), "--data", "{tmp}/d.csv", "--free", "lift_slope_2d"], "a short row",
      files={"d.csv": "mass_g,sink_rate_m_s\n0.32,1.2\n0.38\n0.35,1.25\n"}),
    E("kinematics-trajectory-cut-off", ["kinematics", "{tmp}/k.csv"], "cut off", files={"k.csv": _TRAJ_ROWS[:1500]}),
    E("stats-factor-text", ["stats", "{tmp}/s.csv", "--response", "u", "--by", "mass_g"], "mass_g row 2",
      files={"s.csv": _SUMMARY_ROWS.replace(",1.08,", ",heavy,", 1)}, misread=True),
    E("plot-text-among-numbers", _PLOT, "sink_rate_m_s row 1",
      files={"t.csv": "mass_kg,sink_rate_m_s\n0.0003,fast\n0.0004,1.2\n0.0005,1.3\n"}, misread=True),
    E("plot-column-twice", _PLOT, "given twice",
      files={"t.csv": "mass_kg,sink_rate_m_s,sink_rate_m_s\n0.0003,1,2\n0.0004,1.2,3\n"}, misread=True),
    E("plot-1e308", _PLOT, "magnitude", files={"t.csv": "mass_kg,sink_rate_m_s\n0.0003,1e308\n0.0004,-1e308\n"}),
    E("plot-y-twice", _PLOT + ["--y", "sink_rate_m_s,sink_rate_m_s"], "each column once", files={"t.csv": _TWO_ROWS},
      misread=True),
    E("plot-x-among-y", _PLOT + ["--x", "sink_rate_m_s", "--y", "sink_rate_m_s"], "not the --x column",
      files={"t.csv": _TWO_ROWS}, misread=True),
    E("plot-symlink-loop", ["plot", "{tmp}/a.csv", "--out", "{tmp}/p.png"], "leads nowhere",
      links={"a.csv": "b.csv", "b.csv": "a.csv"}),
]


def _parquet(columns: dict) -> bytes:
    import io

    import pandas as pd

    buf = io.BytesIO()
    pd.DataFrame(columns).to_parquet(buf)
    return buf.getvalue()


CORPUS += [   # Parquet tables: a true/false column read as 1 and 0, text and 1e308 in plot's tables
    E("fit-parquet-true-false", ["fit", str(_AP), "--data", "{tmp}/d.parquet", "--free", "lift_slope_2d"],
      "true/false column", files={"d.parquet": _parquet({"mass_g": [0.32, 0.38], "sink_rate_m_s": [True, False]})}),
    E("stats-parquet-true-false", ["stats", "{tmp}/s.parquet", "--response", "u", "--by", "mass_g"],
      "true/false column", files={"s.parquet": _parquet({"mass_g": [1, 2, 1, 2], "u": [True, False, True, True]})},
      misread=True),
    E("plot-parquet-1e308", ["plot", "{tmp}/t.parquet", "--out", "{tmp}/p.png"], "magnitude",
      files={"t.parquet": _parquet({"mass_kg": [3e-4, 4e-4], "sink_rate_m_s": [1e308, 1.0]})}, misread=True),
    E("plot-parquet-text-among-numbers", ["plot", "{tmp}/t.parquet", "--out", "{tmp}/p.png"], "sink_rate_m_s row 2",
      files={"t.parquet": _parquet({"mass_kg": [3e-4, 4e-4], "sink_rate_m_s": ["1", "x"]})}, misread=True),
]

# ---------------------------------------------------------------- hostile6: classes the generated mutations found
# (tools/case_mutations.py: every shipped case, every leaf key, by category), one entry per class
_DEC_TEXT = DEC.read_text(encoding="utf-8")
_TOL_ENTRY = 'tolerance: {value: 1e-9, assumed: "forces to 1e-9 of the weight'
CORPUS += [
    # an option's refusal named the bare option, not the key of the file (options.formulation)
    E("option-key-named", SHOW, "options.formulation", case=seed_with(r"formulation: printed", "formulation: PRINTED")),
    # a reference value: a denormal compared with (exit 0), a 400-digit integer an OverflowError traceback
    E("reference-denormal", SHOW, "reference.report.values.sink_rate_m_s", misread=True,
      case=seed_with(r"sink_rate_m_s: 1\.402", "sink_rate_m_s: 1.0e-320")),     # a float to YAML: with its point
    E("reference-huge-integer", SHOW, "reference.report.values.sink_rate_m_s",
      case=seed_with(r"sink_rate_m_s: 1\.402", "sink_rate_m_s: 1" + "0" * 400)),
    # a numerics setting written with its provenance: the mapping's other keys were not read
    E("numerics-entry-unknown-key", SHOW, "numerics.tolerance.bogus", misread=True,
      case=_DEC_TEXT.replace(_TOL_ENTRY, 'tolerance: {value: 1e-9, bogus: 1, assumed: "forces to 1e-9 of the weight')),
    E("numerics-entry-provenance-number", SHOW, "numerics.tolerance.assumed", misread=True,
      case=re.sub(r'tolerance: \{value: 1e-9, assumed: "[^"]*"\}', "tolerance: {value: 1e-9, assumed: 5}", _DEC_TEXT)),
    # an sd beyond the case's magnitudes (sampled from by uncertainty, exit 0)
    E("sd-1e308", SHOW, "parameters.mass.sd", misread=True,
      case=seed_with(r"  mass: .*\n", "  mass: {value: 0.35 g, assumed: weighed, sd: 1e308 g}\n")),
    E("sd-denormal", SHOW, "parameters.mass.sd", misread=True,
      case=seed_with(r"  mass: .*\n", "  mass: {value: 0.35 g, assumed: weighed, sd: 1e-320 g}\n")),
    # the three items the fourth audit left: plot's tables of any size, a denormal fold margin
    E("plot-json-rows-cap", ["plot", "{tmp}/v.json", "--out", "{tmp}/p.png"], "at most 200000 rows", timeout=120,
      files={"v.json": "[" + ",".join(f'{{"mass_kg": {i + 1}e-9, "sink_rate_m_s": {i + 1}e-6}}' for i in range(200_001)) + "]"}),
    E("plot-parquet-rows-cap", ["plot", "{tmp}/t.parquet", "--out", "{tmp}/p.png"], "at most 200000 rows",
      timeout=120, files={"t.parquet": _parquet({"mass_kg": [(i + 1) * 1e-9 for i in range(200_001)],
                                                 "sink_rate_m_s": [(i + 1) * 1e-6 for i in range(200_001)]})}),
    E("plot-table-bytes-cap", ["plot", "{tmp}/big.csv", "--out", "{tmp}/p.png"], "at most 67108864 bytes",
      setup="big-csv", timeout=120),
    E("fold-margin-denormal", _OPT + ["--fold-margin", "1e-320"], "--fold-margin", misread=True),
    E("fold-margin-tiny", _OPT + ["--fold-margin", "1e-9"], "--fold-margin", misread=True),
]

# ---------------------------------------------------------------- the audit of cases (tests/test_case_checks.py)
CORPUS += [
    # counts with a dimensionless unit: '1000 %' was 10 strips
    E("count-percent", ["show", str(_A41), "--set", "panels=1000 %"], "without a unit", misread=True),
    E("count-ppm", ["show", str(DEC), "--set", "mesh.strips=1e7 ppm"], "without a unit", misread=True),
    E("count-count", ["show", str(_A41), "--set", "panels=10 count"], "without a unit", misread=True),
    # values each in bounds, impossible together (solved, exit 0)
    E("airplane-Iz-above-Ix-plus-Iy", ["show", str(AIRPLANE), "--set", "inertia.Iz=5000 kg*m^2"], "--set: inertia.Iz",
      misread=True),
    E("airplane-Ixz-not-positive-definite", ["show", str(AIRPLANE), "--set", "inertia.Ixz=2000 kg*m^2"],
      "--set: inertia.Ixz", misread=True),
    E("decelerator-cg-above-the-body", ["show", str(DEC), "--set", "centerbody.cg_height=20 in"],
      "--set: centerbody.cg_height", misread=True),
    E("decelerator-roll-above-twice-pitch", ["show", str(DEC), "--set", "centerbody.roll_inertia=1 slug*ft**2"],
      "--set: centerbody.roll_inertia", misread=True),
    E("decelerator-hems-overlap", ["show", str(DEC), "--set", "fabric.hem_width=4 in"], "--set: fabric.hem_width",
      misread=True),
    E("controls-pitch-inertia-above-m-R2", ["show", str(_A41), "--set", "pitch_inertia=1e-2 kg*m^2"],
      "--set: pitch_inertia", misread=True),
    E("controls-lamina-I33-above-the-sum", ["show", str(_A41), "--set", "inertia=lamina", "--set",
                                            "normal_inertia=1e-4 kg*m^2"], "--set: normal_inertia", misread=True),
    # continue and sweep past the model's checks (traced and solved, exit 0); show never ran them
    E("continue-to-past-a-check", ["continue", str(AIRPLANE), "--param", "controls.aileron_inboard", "--to", "0.99",
                                   "--out", "{tmp}/c.csv"], "--to: controls.aileron_inboard", misread=True),
    E("sweep-grid-past-a-check", ["sweep", str(AIRPLANE), "--grid", "controls.aileron_inboard=0.9:0.99:3", "--out",
                                  "{tmp}/s.csv", "--no-progress"], "--grid: controls.aileron_inboard", misread=True),
    E("show-set-past-a-check", ["show", str(AIRPLANE), "--set", "fuselage.cabin_length=10 m"],
      "--set: fuselage.cabin_length", misread=True),
]

# ---------------------------------------------------------------- round 3: commands the consistency checks missed
CORPUS += [
    # an impossible body was the optimum (exit 0), gave coefficients, was fitted
    E("optimize-box-with-impossible-bodies", ["optimize", str(CONTROLS), "--design",
                                              "pitch_inertia=5e-6 kg*m^2:3e-4 kg*m^2", "--minimize", "sink_rate_m_s"],
      "design: pitch_inertia: pitch_inertia at most mass span^2", misread=True),
    E("coefficients-aileron-past-its-end", ["coefficients", str(AIRPLANE), "--set", "controls.aileron_inboard=0.97",
                                            "--alpha", "60 deg", "--omega", "0.3"],
      "--set: controls.aileron_inboard", misread=True),
    E("fit-row-of-an-impossible-body", ["fit", str(CONTROLS), "--data", "{tmp}/d.csv", "--free", "roll_angle"],
      "row 2: mass: pitch_inertia at most mass span^2", misread=True,
      files={"d.csv": "mass_g,sink_rate_m_s\n5.26,1.25\n0.3,0.5\n1.0,0.7\n"}),
]
