"""``groanlab demo``: the main job on the bundled example recordings, step by step.

Each step is a real ``groanlab`` command (shown as it would be typed) run in this
process: inspect a recording, analyse it, find the stick-slip events of a measured
Colas 2019 friction signal, analyse a small test campaign (8 stops of the test bench:
2 directions x 2 pressures x 2 disc temperatures, groanlab CSV) into a results store
with its overview page, and end by validating the three versions of the synthetic rig
recording (CSV, MCAP per-sample Imu, MCAP batched; made by the independent test bench,
not by groanlab's engine) against the preset with the same parameters, each with a
Rerun ``.rrd`` and an HTML/JSON/JUnit report. An index page links the reports. The
steps on measurements come first: on an empty kernel cache the engine's kernel, which
the validations need, compiles in other processes meanwhile.

The recordings come from the source tree's ``recordings/`` folder; when groanlab is
installed without it, the synthetic ones are made afresh (:mod:`groanlab.app.examples`) in
the output folder. No step needs the network.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import shlex
import subprocess
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from groanlab._util.atomic import make_folder
from groanlab.app.examples import SPECS, write_examples
from groanlab.cli import main as cli_main
from groanlab.engine import precompile
from groanlab.errors import GroanlabError
from groanlab.viz import write_index
from groanlab.viz.report.pdf import prints_in_background

DEFAULT_OUT = Path("groanlab-demo")
SOURCE_RECORDINGS = Path(__file__).resolve().parents[2] / "recordings"
COLAS_EXAMPLE = Path("colas2019") / "k1002Nm_v42_excerpt30s.mat"
#: The demo's campaign: cells of groanlab.testbench.campaign, one stop each.
CAMPAIGN_PRESSURES_BAR, CAMPAIGN_TEMPERATURES_C = (5, 15), (20, 110)
CAMPAIGN_DURATION_S = 0.5


@dataclass(frozen=True)
class Step:
    """One demo step: a title and the ``groanlab`` arguments it runs."""

    title: str
    argv: list[str]

    @property
    def command(self) -> str:
        """The step as a user would type it."""
        return "groanlab " + shlex.join(self.argv)


def recordings_folder(out: Path) -> Path:
    """The bundled recordings, or freshly made synthetic ones under ``out/recordings``."""
    if all((SOURCE_RECORDINGS / name).is_file() for name in SPECS):
        return SOURCE_RECORDINGS
    folder = out / "recordings"
    write_examples(folder)
    return folder


def campaign_folder(out: Path) -> Path:
    """The demo campaign's recordings under ``out/campaign/recordings`` (made once)."""
    from groanlab.testbench.campaign import TRUTH_FILE, campaign_cells, write_campaign

    folder = out / "campaign" / "recordings"
    if not (folder / TRUTH_FILE).is_file():
        cells = campaign_cells(pressures=CAMPAIGN_PRESSURES_BAR,
                               temperatures=CAMPAIGN_TEMPERATURES_C)
        write_campaign(folder, cells, repeats=1, duration_s=CAMPAIGN_DURATION_S,
                       progress=None)
    return folder


#: What the process of :func:`start_campaign_folder` runs (``python -c``; argument: out),
#: at a lower priority: on an empty kernel cache the compile, which the validations wait
#: for, goes first, and the recordings are written on the time the cores have left.
CAMPAIGN_COMMAND = ("import os, sys; from pathlib import Path; os.nice(10); "
                    "from groanlab.app.demo import campaign_folder; "
                    "campaign_folder(Path(sys.argv[1]))")


def start_campaign_folder(out: Path) -> subprocess.Popen | None:
    """Start writing the campaign's recordings (:func:`campaign_folder`) in another
    process, so that the test bench's stops are simulated while the first steps run;
    ``None`` if it cannot be started (:func:`wait_campaign_folder` then writes them)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        p for p in (str(Path(__file__).resolve().parents[2]), os.environ.get("PYTHONPATH"))
        if p)}
    try:
        return subprocess.Popen([sys.executable, "-c", CAMPAIGN_COMMAND, str(out)], env=env,
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
    except OSError:
        return None


def wait_campaign_folder(writer: subprocess.Popen | None, out: Path) -> Path:
    """Wait for the process of :func:`start_campaign_folder`; whatever it did not write,
    :func:`campaign_folder` writes here (and says so, if it fails)."""
    if writer is not None:
        writer.wait()
    return campaign_folder(out)


def steps(recordings: Path, out: Path) -> list[Step]:
    """The demo's commands, in order (the one list): first those on measurements alone,
    then the validations, whose model runs wait for the engine's kernel on an empty
    kernel cache (its compile runs meanwhile: :func:`run_demo`)."""
    from groanlab.testbench.campaign import PATTERN

    batched = recordings / "rig_caliper_disc_batched.mcap"
    plan = [
        Step("what is in a recording", ["inspect", str(batched)]),
        Step("stick phases and spectrum of the rig recording",
             ["analyze", str(batched), "--rrd", str(out / "analysis_rig.rrd")]),
    ]
    colas = recordings / COLAS_EXAMPLE
    if colas.is_file():
        plan.append(Step("stick-slip events in measured data (Colas et al. 2019)",
                         ["analyze", str(colas)]))
    plan.append(Step("a test campaign: which stops groan, at what frequency, how loud",
                     ["campaign", str(out / "campaign" / "recordings"), "--pattern", PATTERN,
                      "-o", str(out / "campaign" / "store")]))
    for spec in SPECS:
        name = Path(spec).stem
        plan.append(Step(f"validate {name} against its model",
                         ["validate", str(recordings / spec), "--rrd", str(out / f"{name}.rrd"),
                          "--report", str(out / name)]))
    return plan


def run_step(step: Step, *, as_json: bool) -> tuple[int, Any]:
    """Run one step; with ``as_json`` capture and parse its JSON instead of printing."""
    if not as_json:
        return cli_main(step.argv), None
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        code = cli_main([*step.argv, "--json"])
    text = buffer.getvalue().strip()
    return code, json.loads(text) if text else None


def write_reports_index(out: Path) -> Path:
    """``out/index.html`` linking every validation report the demo wrote."""
    entries = []
    for spec in SPECS:
        name = Path(spec).stem
        results = out / name / "results.json"
        validation = json.loads(results.read_text(encoding="utf-8")) if results.is_file() else None
        entries.append({"name": name, "validation": validation,
                        "report": out / name / "report.html" if validation else None,
                        "error": None if validation else "no report written"})
    return write_index(out, entries)


@contextlib.contextmanager
def _stopped_at_the_end(process: subprocess.Popen | None) -> Iterator[None]:
    """Kill ``process`` if it is still running when the block ends (an interrupted demo)."""
    try:
        yield
    finally:
        if process is not None and process.poll() is None:
            process.kill()
            process.wait()


def run_demo(out: Path = DEFAULT_OUT, *, as_json: bool = False,
             echo: Callable[[str], None] = print) -> dict[str, Any]:
    """Run every step; return a summary (the JSON of ``groanlab demo --json``).

    Returns
    -------
    dict
        ``{"out": str, "steps": [{"title", "command", "exit_code", "result"}], "outputs":
        {"rrd": [...], "reports": [...], "index": str}, "exit_code": int}``
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise GroanlabError(f"out {out}: exists and is not a folder", parameters=("out",))
    make_folder(out, parameter="out")
    # an empty kernel cache: the engine's kernel compiles meanwhile, ready by the validations
    precompile.warm_up()
    writer = start_campaign_folder(out)
    recordings = recordings_folder(out)
    done = []
    # Chromium prints each report's PDF on the other core while the next steps run
    with prints_in_background() as failed_prints, _stopped_at_the_end(writer):
        for step in steps(recordings, out):
            if step.argv[0] == "campaign":
                wait_campaign_folder(writer, out)
            if not as_json:
                echo(f"\n== {step.title}\n$ {step.command}")
            code, result = run_step(step, as_json=as_json)
            done.append({"title": step.title, "command": step.command, "exit_code": code,
                         "result": result})
    for path, message in failed_prints:
        print(f"error: {path}: {message}", file=sys.stderr)
    index = write_reports_index(out)
    codes = [s["exit_code"] for s in done]
    exit_code = 2 if any(c >= 2 for c in codes) or failed_prints else (1 if any(codes) else 0)
    return {
        "out": str(out),
        "recordings": str(recordings),
        "steps": done,
        "outputs": {"rrd": sorted(str(p) for p in out.glob("*.rrd")),
                    "reports": [str(out / Path(s).stem / "report.html") for s in SPECS],
                    "index": str(index),
                    "campaign": str(out / "campaign" / "store" / "overview.html")},
        "exit_code": exit_code,
    }


def where_it_went(summary: dict[str, Any]) -> str:
    """The closing lines of the human demo: what was written and how to open it."""
    outputs = summary["outputs"]
    lines = ["", "== where everything went", f"output folder: {summary['out']}",
             f"reports:  open {outputs['index']} in a browser (links every report)"]
    lines += [f"          {r}" for r in outputs["reports"]]
    if outputs.get("campaign"):
        lines.append(f"campaign: open {outputs['campaign']} (occurrence maps, sortable table;"
                     " store: recordings.parquet, groanlab campaign STORE --query SQL)")
    lines.append("rerun:    `rerun FILE.rrd` opens one in the Rerun viewer (it comes with "
                 "groanlab):")
    lines += [f"          {r}" for r in outputs["rrd"]]
    failed = [s["command"] for s in summary["steps"] if s["exit_code"]]
    lines.append("every step succeeded" if not failed else
                 "steps that did not pass: " + "; ".join(failed))
    return "\n".join(lines)
